// The real-time loop shared by the LCM and CAN transports (emulator/src/rt_loop.hpp),
// driven by a port whose controller is the in-process firmware answering at once.
#include <gtest/gtest.h>

#include "helpers.hpp"
#include "rt_loop.hpp"

using namespace satmd::emu;
using namespace satmd::emu::test;

namespace {

// Each frame is answered as it is sent; the answer to sample k is applied at
// sample instant k + 1 (controller.delay_samples = 1, a command on time).
// serve_until does not wait, so the run is as fast as the CPU allows.
class InprocPort {
public:
    explicit InprocPort(const RigConfig &rc) : link_(make_link("inproc", rc)) {}
    void serve_until(Clock::time_point) { ++serves; }
    template <class Rig>
    void take_commands(Rig &rig, int64_t k, bool instant, const SendTimes &sent, RtStats &rt) {
        if (!instant || k == 0) return;
        EXPECT_NE(sent.match(k - 1, rt.frames), nullptr);
        rig.set_cmd(answer_);
        ++rt.cmds_applied;
    }
    void send(const SensorFrame &f, bool last, double) {
        answer_ = link_->exchange(f).cmd_V;
        seqs.push_back(f.seq);
        lasts += last;
        last_seq = last ? f.seq : last_seq;
    }
    void on_row(const double *) { ++rows; }

    std::vector<int64_t> seqs;
    uint64_t serves = 0, rows = 0, lasts = 0;
    int64_t last_seq = -1;

private:
    std::unique_ptr<ControllerLink> link_;
    double answer_ = 0;
};

} // namespace

TEST(RtLoop, OnTimeCommandsGiveTheLockstepRun) {
    const RigConfig rc = config("fw-davbg", {"excitation.duration_s=1", "controller.delay_samples=1"});
    const RunResult lockstep = run(rc);
    InprocPort port(rc);
    RtStats rt;
    const RunResult r = run_realtime(rc, port, RtLoopSpec{"test", 0, 4, 64}, rt);
    ASSERT_EQ(r.rows, lockstep.rows);
    EXPECT_EQ(r.trace, lockstep.trace); // bit for bit
    EXPECT_EQ(r.counters.cmd_changes, lockstep.counters.cmd_changes);
    EXPECT_EQ(r.counters.frames, 500u);
    EXPECT_EQ(rt.frames, 500u);
    EXPECT_EQ(frame_count(rc), 500);
    EXPECT_EQ(port.seqs.front(), 0);
    EXPECT_EQ(port.seqs.back(), 499);
    EXPECT_EQ(port.lasts, 1u); // only the final frame is flagged last
    EXPECT_EQ(port.last_seq, 499);
    EXPECT_EQ(rt.syncs, 10000u / 4); // 1 s at 10 kHz, every sync_steps steps
    EXPECT_EQ(port.serves, rt.syncs);
    EXPECT_EQ(port.rows, r.rows);
    EXPECT_EQ(rt.cmds_applied, 499u);
}

TEST(RtLoop, SendTimesKeepTheLastSlotsOnly) {
    SendTimes sent(4);
    for (int64_t k = 0; k < 10; ++k) sent.stamp(k);
    EXPECT_NE(sent.match(9, 10), nullptr);
    EXPECT_NE(sent.match(6, 10), nullptr);
    EXPECT_EQ(sent.match(5, 10), nullptr); // older than the last 4
    EXPECT_EQ(sent.match(10, 10), nullptr); // not sent yet
    EXPECT_EQ(sent.match(-1, 10), nullptr);
}

TEST(RtLoop, LatencyQuantilesByNearestRank) {
    Latency l;
    EXPECT_EQ(l.q(0.5), 0.0);
    for (int i = 1; i <= 100; ++i) l.add(i);
    EXPECT_EQ(l.q(0.5), 50.0);
    EXPECT_EQ(l.q(0.99), 99.0);
    EXPECT_EQ(l.max(), 100.0);
    std::vector<std::pair<std::string, double>> c;
    l.put(c, "rtt", true);
    ASSERT_EQ(c.size(), 4u);
    EXPECT_EQ(c[3].first, "rtt_samples");
    EXPECT_EQ(c[3].second, 100.0);
}

// a long run: beyond the exact samples the histogram keeps memory fixed, quantiles within 0.25 %
TEST(RtLoop, LatencyOfALongRunBoundedAndWithinAQuarterPercent) {
    Latency l;
    const int n = 4 * static_cast<int>(Latency::kExact);
    for (int i = 1; i <= n; ++i) l.add(0.001 * i); // 0.001 .. 262 us
    EXPECT_EQ(l.count(), static_cast<size_t>(n));
    EXPECT_NEAR(l.q(0.5), 0.0005 * n, 0.0025 * 0.0005 * n);
    EXPECT_NEAR(l.q(0.99), 0.00099 * n, 0.0025 * 0.00099 * n);
    EXPECT_DOUBLE_EQ(l.max(), 0.001 * n);
    l.add(5e7); // beyond the last bin: counted there, the max exact
    EXPECT_DOUBLE_EQ(l.max(), 5e7);
    EXPECT_LE(l.q(1.0), 5e7);
}
