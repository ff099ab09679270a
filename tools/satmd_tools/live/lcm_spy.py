"""`make spy`: lcm-spy with the satmd types, watching a live loop (no packet leaves lo).

    python -m satmd_tools.live.lcm_spy [--jar build/satmd-lcmtypes.jar] [--demo MODEL | --no-demo]
                                  [--duration S] [--screenshot PNG --after S]

In a fresh private namespace: lcm-spy with our jar on its classpath (every SATMD_* channel
decodes) and, unless --no-demo, a real-time loop of MODEL to watch; closing the window ends
it. --screenshot grabs the X display after S seconds (under Xvfb) and exits.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import threading
import time

from .. import binaries
from ..bus import lcm_netns, lcm_run


def spy_command(jar: str) -> list:
    import lcm
    share = os.path.join(os.path.dirname(os.path.dirname(lcm.__file__)), "share", "java")
    cp = [os.path.join(share, j) for j in ("lcm.jar", "jchart2d-3.2.2.jar",
                                           "xmlgraphics-commons-1.3.1.jar", "jide-oss-2.9.7.jar")]
    return ["java", "-server", "-Djava.net.preferIPv4Stack=true", "-Xmx256m", "-cp",
            os.pathsep.join([*cp, os.path.abspath(jar)]), "lcm.spy.Spy",
            "--lcm-url", os.environ.get("LCM_DEFAULT_URL", lcm_netns.URL)]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="satmd spy")
    ap.add_argument("--jar", default=os.path.join(binaries.build_dir(), "satmd-lcmtypes.jar"))
    ap.add_argument("--demo", default="fw-davbg", metavar="MODEL")
    ap.add_argument("--no-demo", action="store_true")
    ap.add_argument("--duration", type=float, default=600.0, help="demo length [s]")
    ap.add_argument("--screenshot", metavar="PNG")
    ap.add_argument("--after", type=float, default=10.0)
    a = ap.parse_args(argv)
    if not os.path.isfile(a.jar):
        print(f"satmd spy: error: '{a.jar}' not built (make build)", file=sys.stderr)
        return 2
    if not os.environ.get("DISPLAY"):
        print("satmd spy: error: no X display (DISPLAY is not set); lcm-spy is a GUI "
              "(e.g. `Xvfb :99 & DISPLAY=:99 make spy`)", file=sys.stderr)
        return 2
    if not lcm_netns.inside():
        ok, why = lcm_netns.available()
        if not ok:
            print(f"satmd spy: error: no private network namespace ({why})", file=sys.stderr)
            return 1
        args = sys.argv[1:] if argv is None else list(argv)
        return lcm_netns.run([sys.executable, "-m", "satmd_tools.live.lcm_spy", *args]).returncode
    spy = subprocess.Popen(spy_command(a.jar))
    demo = None
    if not a.no_demo:
        out = os.path.join(os.environ.get("TMPDIR", "/tmp"), "satmd-spy-demo")

        def loop():
            try:
                lcm_run.run_loop(a.demo, [f"excitation.duration_s={a.duration:g}"], None, out,
                                 realtime=True, quiet=False)
            except Exception as e:  # the spy stays up; say why the demo ended
                print(f"satmd spy: demo loop ended: {e}", file=sys.stderr)
        demo = threading.Thread(target=loop, daemon=True)
        demo.start()
    if a.screenshot:
        time.sleep(a.after)
        from PIL import ImageGrab
        ImageGrab.grab(xdisplay=os.environ.get("DISPLAY")).save(a.screenshot)
        print(f"satmd spy: screenshot {a.screenshot}")
        spy.terminate()
        spy.wait()
        os._exit(0)  # the demo thread's processes die with the namespace
    spy.wait()
    return 0


if __name__ == "__main__":
    sys.exit(main())
