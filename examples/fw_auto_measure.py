"""fw-auto's figures for the note: off-tuning table, down-sweep, 5 % frequency steps (dwell H
against the sweep's H, estimator settling), random force, estimator accuracy on the sweep,
noise seeds and offsets.

    PYTHONPATH=tools .venv/bin/python examples/fw_auto_measure.py     (~1 min, one worker)
"""
import json
import os
import subprocess
import sys
import tempfile

import numpy as np

from satmd_tools import binaries
from satmd_tools.run import fastpath
from satmd_tools.analysis import frm, rundata

EMU = binaries.rig_emu_path()
TMP = tempfile.mkdtemp(prefix="fw-auto-measure-")


def trace_run(model, sets, name):
    """a run with the controller trace (float32 rows f_hz, w, f_ref_hz, spread per step)"""
    out = os.path.join(TMP, name)
    args = [EMU, "run", "--model", model, "--out", out, "--quiet"]
    for k, v in sets.items():
        args += ["--set", f"{k}={v}"]
    subprocess.run(args, check=True, stdout=subprocess.DEVNULL,
                   env=dict(os.environ, SATMD_CTL_TRACE=out + ".tr"))
    tr = np.fromfile(out + ".tr", dtype=np.float32).reshape(-1, 4)
    return tr, np.load(out + ".npy"), json.load(open(out + ".json"))


def off_tuning():
    print("off-tuning, I1 / I2 (primary.detune):")
    for m in ["fw-auto", "fw-davbg", "ref-isa", "ref-op"]:
        row = []
        for dl in [-0.08, -0.04, 0.0, 0.04, 0.08]:
            r = fastpath.evaluate_indices(m, {"primary.detune": dl})
            row.append(r["I1"])
            print(f"  {m:9s} {dl:+.2f}  {r['I1']:.3f} / {r['I2']:.3f}", flush=True)
        print(f"  {m:9s} worst I1 over +-4, +-8 %: {max(row[:2] + row[3:]):.3f}")


def down_sweep():
    for m in ["fw-auto", "fw-davbg", "ref-isa"]:
        up = fastpath.evaluate_indices(m, {})
        dn = fastpath.evaluate_indices(m, {"excitation.f_start": 35, "excitation.f_stop": 11})
        print(f"down-sweep {m}: I1 {up['I1']:.3f} -> {dn['I1']:.3f} ({100 * (dn['I1'] / up['I1'] - 1):+.2f} %), "
              f"I2 {up['I2']:.3f} -> {dn['I2']:.3f} ({100 * (dn['I2'] / up['I2'] - 1):+.2f} %)")


def random_force():
    for m in ["fw-auto", "fw-davbg", "ref-isa", "ref-op"]:
        r = fastpath.evaluate_indices(m, {"excitation.kind": "random"})
        print(f"random {m}: x RMS {r['x_rms_m'] * 1e6:.2f} um, peak {r['x_peak_m'] * 1e6:.1f} um, "
              f"x'' RMS {r['a_rms_mps2']:.3f} m/s^2, peak {r['a_peak_mps2']:.2f}")


def robustness():
    n = fastpath.evaluate_indices("fw-auto", {})
    for key, vals in [("sim.seed", [2, 3, 4, 5]), ("sensors.accel_bias_mps2", [0.025, 0.075])]:
        for v in vals:
            r = fastpath.evaluate_indices("fw-auto", {key: v})
            print(f"fw-auto {key}={v}: I1 {r['I1']:.4f} ({100 * (r['I1'] / n['I1'] - 1):+.2f} %)")


def estimator():
    # chirp accuracy
    tr,d,j=trace_run('fw-auto',{},'chirp')
    t=np.arange(len(tr))/500.; ftrue=11+24*t/200
    sel=(t>5)
    err=tr[sel,0]/ftrue[sel]-1
    print('chirp: est error RMS %.3f%% , |err| p99 %.2f%%, max %.2f%%, mean (lag) %.3f%%'%(100*np.sqrt(np.mean(err**2)),100*np.percentile(abs(err),99),100*abs(err).max(),100*err.mean()))
    for lo,hi in [(0.5,0.9),(0.9,1.1),(1.1,1.5)]:
        s2=sel&(ftrue/23>=lo)&(ftrue/23<hi); e=tr[s2,0]/ftrue[s2]-1
        print('  r %.1f-%.1f RMS %.3f%% max %.2f%%'%(lo,hi,100*np.sqrt(np.mean(e**2)),100*abs(e).max()))
    # steps: 5 % steps from r=0.85 to 1.15, 10 s dwell
    fr=[23*r for r in np.arange(0.85,1.151,0.05)]
    st=','.join('%.4f'%f for f in fr)
    tr,d,j=trace_run('fw-auto',{'excitation.kind':'steps','excitation.steps':st,'excitation.dwell_s':10,'excitation.duration_s':10*len(fr)},'steps')
    t=np.arange(len(tr))/500.
    run=rundata.load_npy_pair(os.path.join(TMP, 'chirp.npy'))
    est=frm.welch_h1(run['force_N'], run['x_m'], run.rate_hz)
    r_s,H_s=frm.normalise(est, run.k_Npm, run.f_primary_hz)
    k=run.k_Npm; F0=160.
    print('steps (10 s dwells, 5 % apart): r, dwell H (last 5 s), sweep H(r), diff, estimator settling to 1 % after the step')
    for i,f in enumerate(fr):
        a=(d[:,0]>=10*i+5)&(d[:,0]<10*i+10)
        x=d[a,2]-d[a,2].mean(); tt_=d[a,0]; ph=2*np.pi*f*tt_
        Hd=2*abs(np.mean(x*np.exp(-1j*ph)))/(F0/k)  # the fundamental's amplitude
        Hs=np.interp(f/23, r_s, H_s)
        ti=(t>=10*i)&(t<10*i+10); e=np.abs(tr[ti,0]/f-1); tt=t[ti]-10*i
        first=tt[np.argmax(e<0.01)]; inside=np.mean(e[tt>5]<0.02); med=np.median(e[tt>5])
        print('  r %.2f  H %.3f  sweep %.3f  %+.1f%%  first within 1%%: %.3f s, 2nd half: median |err| %.2f%%, within 2%% %.0f%% of the time'%(f/23,Hd,Hs,100*(Hd/Hs-1),first,100*med,100*inside))
    # random: estimate vs the response's mean zero-crossing frequency
    tr,d,j=trace_run('fw-auto',{'excitation.kind':'random'},'rand')
    x=d[:,2]; zc=np.sum(np.diff(np.sign(x-x.mean()))!=0)/2/d[-1,0]
    print('random: estimate mean %.2f Hz, p10 %.2f p90 %.2f, x zero-crossing rate %.2f Hz, broadband flag %.0f%% of the time'%(tr[2500:,0].mean(),*np.percentile(tr[2500:,0],[10,90]),zc,100*np.mean(np.sqrt(tr[2500:,3])>0.12)))
    print('counters', {k:v for k,v in j['counters']['controller'].items() if 'auto' in k or 'adapt' in k})

if __name__ == "__main__":
    off_tuning()
    down_sweep()
    estimator()
    random_force()
    robustness()
