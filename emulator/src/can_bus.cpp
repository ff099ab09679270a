// satmd emulator: the rig's side of SocketCAN. See can_bus.hpp.
#include "can_bus.hpp"

#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <stdexcept>

#include "satmd_emu/params.hpp"

namespace satmd::emu {

namespace {

canc_sample_t to_sample(const SensorFrame &f, uint8_t flags) {
    canc_sample_t s{};
    s.seq = static_cast<uint32_t>(f.seq);
    s.sync_flags = flags;
    s.accel.accel_primary_mps2 = f.accel_primary_mps2;
    s.accel.accel_aux_mps2 = f.accel_aux_mps2;
    s.lvdt.lvdt_primary_m = f.lvdt_primary_m;
    s.lvdt.lvdt_rel_m = f.lvdt_rel_m;
    s.exc.accel_shaker_mps2 = f.accel_shaker_mps2;
    s.exc.force_N = f.force_N;
    return s;
}

} // namespace

SensorFrame quantise(const SensorFrame &f, uint64_t &warnings) {
    canc_frame_t fr[4];
    const canc_sample_t s = to_sample(f, 0);
    if (canc_encode_sample(&s, fr) != CANC_OK) ++warnings;
    SensorFrame q = f;
    canc_msg_data_t m;
    for (const canc_frame_t &x : fr) {
        canc_decode(&x, &m);
        if (m.msg == CANC_MSG_RIG_ACCEL) {
            q.accel_primary_mps2 = m.u.accel.accel_primary_mps2;
            q.accel_aux_mps2 = m.u.accel.accel_aux_mps2;
        } else if (m.msg == CANC_MSG_RIG_LVDT) {
            q.lvdt_primary_m = m.u.lvdt.lvdt_primary_m;
            q.lvdt_rel_m = m.u.lvdt.lvdt_rel_m;
        } else if (m.msg == CANC_MSG_RIG_EXC) {
            q.accel_shaker_mps2 = m.u.exc.accel_shaker_mps2;
            q.force_N = m.u.exc.force_N;
        }
    }
    q.disp_m = 0.0f;
    q.vel_mps = 0.0f;
    q.relvel_mps = 0.0f;
    return q;
}

float quantise_cmd(float cmd_V, uint32_t flags) {
    canc_msg_data_t m{};
    m.msg = CANC_MSG_CTRL_CMD;
    m.u.cmd.cmd_V = cmd_V;
    m.u.cmd.flags = static_cast<uint8_t>(flags & 0xFFu);
    canc_frame_t fr;
    canc_encode(&m, &fr);
    canc_decode(&fr, &m);
    return m.u.cmd.cmd_V;
}

SampleLog::SampleLog(const std::string &path) : path_(path) {
    if (path.empty()) return;
    f_ = std::fopen(path.c_str(), "w");
    if (!f_) throw ConfigError("--can-log " + path + ": cannot open for writing");
    std::fputs("seq,t_s,accel_primary_mps2,accel_aux_mps2,lvdt_primary_m,lvdt_rel_m,accel_shaker_mps2,force_N,"
               "cmd_V,cmd_seq\n",
               f_);
}

SampleLog::~SampleLog() {
    if (f_) std::fclose(f_);
}

namespace {
// on the disk (a device or a pipe that cannot be synced counts as written)
bool can_log_synced(std::FILE *f) { return ::fsync(::fileno(f)) == 0 || errno == EINVAL || errno == EROFS; }
} // namespace

void SampleLog::close() {
    if (!f_) return;
    const bool ok = std::fflush(f_) == 0 && !std::ferror(f_) && can_log_synced(f_);
    const int e = errno;
    const bool closed = std::fclose(f_) == 0;
    f_ = nullptr;
    if (!ok || !closed)
        throw std::runtime_error("--can-log " + path_ + ": write failed: " + std::strerror(e) +
                                 " (the log is incomplete)");
}

void SampleLog::row(const SensorFrame &q, double cmd_V, int64_t cmd_seq) {
    if (!f_) return;
    if (std::ferror(f_))
        throw std::runtime_error("--can-log " + path_ + ": write failed: " + std::strerror(errno) +
                                 " (the log is incomplete)");
    std::fprintf(f_, "%lld,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%lld\n", static_cast<long long>(q.seq), q.t_s,
                 static_cast<double>(q.accel_primary_mps2), static_cast<double>(q.accel_aux_mps2),
                 static_cast<double>(q.lvdt_primary_m), static_cast<double>(q.lvdt_rel_m),
                 static_cast<double>(q.accel_shaker_mps2), static_cast<double>(q.force_N), cmd_V,
                 static_cast<long long>(cmd_seq));
}

CanBus::CanBus(const std::string &iface) {
    char err[300];
    // the controller's blocks: commands 0x0xx, telemetry 0x2xx; our own 0x1xx stays out
    const cansock_filter_t filt[] = {{0x000u, 0x700u}, {0x200u, 0x700u}};
    if (cansock_open(&sock_, iface.c_str(), filt, 2, err, sizeof err) != 0) throw std::runtime_error(err);
    canc_rx_init(&rx_, CANC_MAX_DELTA);
    ctrl_.fill(0);
}

CanBus::~CanBus() { cansock_close(&sock_); }

void CanBus::send_sample(const SensorFrame &f, uint8_t flags, double t_s) {
    canc_frame_t fr[4];
    const canc_sample_t s = to_sample(f, flags);
    if (canc_encode_sample(&s, fr) != CANC_OK) ++encode_warnings;
    for (const canc_frame_t &x : fr) send(x);
    if (f.seq % 50 == 0) {
        canc_msg_data_t m{};
        m.msg = CANC_MSG_RIG_TIME;
        m.counter = time_counter_;
        time_counter_ = static_cast<uint8_t>((time_counter_ + 1u) & 0xFu);
        m.u.time.rig_time_us = static_cast<uint64_t>(std::llround(t_s * 1e6));
        canc_frame_t x;
        canc_encode(&m, &x);
        send(x);
    }
}

void CanBus::drain() {
    cansock_frame_t sf;
    uint64_t t_ns = 0;
    for (;;) {
        const cansock_rx_kind_t k = cansock_recv(&sock_, &sf, &t_ns);
        if (k == CANSOCK_NONE) return;
        if (k == CANSOCK_FAIL) throw std::runtime_error(std::string("CAN receive on ") + sock_.iface + " failed");
        if (k == CANSOCK_ERROR) {
            std::fprintf(stderr, "rig-emu: CAN error frame on %s: %s\n", sock_.iface,
                         cansock_err_class_name(sock_.last_err_class));
            continue;
        }
        if (k == CANSOCK_OTHER) {
            ++rx_.counters.rx_unknown_id;
            continue;
        }
        canc_frame_t f{sf.id, sf.dlc, {}};
        std::memcpy(f.data, sf.data, sizeof f.data);
        canc_msg_data_t m;
        if (canc_rx_accept(&rx_, &f, &m) == CANC_OK) take(m);
    }
}

void CanBus::take(const canc_msg_data_t &m) {
    switch (m.msg) {
    case CANC_MSG_CTRL_CMD:
        if (have_cmd) {
            if (keep_all_cmds)
                cmd_queue.emplace_back(cmd, cmd_rx);
            else
                ++cmds_superseded;
        }
        cmd = m.u.cmd;
        cmd_rx = Clock::now();
        have_cmd = true;
        ++cmds_received;
        break;
    case CANC_MSG_CTRL_STATUS:
        status = m.u.status;
        have_status = true;
        break;
    case CANC_MSG_CTRL_COUNTERS:
        if (m.u.counter.index < ctrl_.size()) {
            ctrl_[m.u.counter.index] = m.u.counter.value;
            have_counters = true;
        }
        break;
    default:
        ++rx_ignored;
        break;
    }
}

void CanBus::serve_until(Clock::time_point due, bool stop_on_cmd) {
    for (;;) {
        if (Clock::now() >= due) {
            drain(); // late: take what is there, do not wait
            return;
        }
        if (wait_fd(sock_.fd, due) == 0) return; // due (or a signal)
        drain();
        if (stop_on_cmd && have_cmd) return;
    }
}

bool CanBus::next_cmd(Clock::time_point deadline) {
    serve_until(deadline, true);
    if (!have_cmd) return false; // timeout
    have_cmd = false;
    return true;
}

bool CanBus::pop_cmd(canc_cmd_t &c, Clock::time_point &rx) {
    if (!cmd_queue.empty()) { // older ones first, the newest is cmd
        c = cmd_queue.front().first;
        rx = cmd_queue.front().second;
        cmd_queue.pop_front();
        return true;
    }
    if (!have_cmd) return false;
    c = cmd;
    rx = cmd_rx;
    have_cmd = false;
    return true;
}

bool CanBus::wait_controller(double s) {
    serve_until(Clock::now(), false);
    const auto end = due_at(Clock::now(), s);
    while (!have_status && Clock::now() < end) serve_until(std::min(end, Clock::now() + std::chrono::milliseconds(20)));
    return have_status;
}

void CanBus::add_counters(std::vector<std::pair<std::string, double>> &out) const {
    const canc_rx_counters_t &c = rx_.counters;
    out.push_back({"rig_rx_ok", c.rx_ok});
    out.push_back({"rig_rx_crc", c.rx_crc});
    out.push_back({"rig_rx_repeated", c.rx_repeated});
    out.push_back({"rig_rx_sequence", c.rx_sequence});
    out.push_back({"rig_rx_dlc", c.rx_dlc});
    out.push_back({"rig_rx_unknown_id", c.rx_unknown_id});
    out.push_back({"rig_rx_lost", c.rx_lost});
    out.push_back({"rig_rx_kernel_drops", sock_.rx_kernel_drops});
    out.push_back({"rig_rx_error_frames", static_cast<double>(sock_.rx_error_frames)});
    out.push_back({"rig_tx_frames", static_cast<double>(sock_.tx_frames)});
    out.push_back({"rig_tx_retries", static_cast<double>(sock_.tx_retries)});
    out.push_back({"rig_tx_dropped", static_cast<double>(sock_.tx_dropped)});
    out.push_back({"rig_encode_warnings", static_cast<double>(encode_warnings)});
    out.push_back({"rig_cmds_received", static_cast<double>(cmds_received)});
    out.push_back({"rig_cmds_superseded", static_cast<double>(cmds_superseded)});
    if (have_counters)
        for (unsigned i = 0; i < CANC_CNT_COUNT; ++i)
            out.push_back({std::string("can_ctrl_") + canc_counter_name(static_cast<canc_counter_idx_t>(i)), ctrl_[i]});
}

} // namespace satmd::emu
