// satmd emulator: the rig's side of LCM. See lcm_bus.hpp.
#include "lcm_bus.hpp"

#include <arpa/inet.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <stdexcept>

#include "satmd_emu/params.hpp" // ConfigError
#include "satmd_io/lcm_url.h"
#include "satmd_io/udpm_direct.h"

namespace satmd::emu {

namespace {

// the URL to use, refused before liblcm sees it if liblcm would block on it or cannot use it
std::string url_of(const LcmOptions &o) {
    const char *env = std::getenv("LCM_DEFAULT_URL");
    std::string url = !o.url.empty() ? o.url : env ? env : "";
    char err[300];
    if (lcm_url_check(url.c_str(), err, sizeof err) != 0) throw ConfigError(err);
    return url;
}

satmd::sensor_frame to_msg(const SensorFrame &f, int32_t flags) {
    satmd::sensor_frame m;
    m.utime = rt_wall_utime();
    m.seq = f.seq;
    m.t_s = f.t_s;
    m.accel_shaker_mps2 = f.accel_shaker_mps2;
    m.accel_primary_mps2 = f.accel_primary_mps2;
    m.accel_aux_mps2 = f.accel_aux_mps2;
    m.lvdt_primary_m = f.lvdt_primary_m;
    m.lvdt_rel_m = f.lvdt_rel_m;
    m.force_N = f.force_N;
    m.disp_m = f.disp_m;
    m.vel_mps = f.vel_mps;
    m.relvel_mps = f.relvel_mps;
    m.flags = flags;
    return m;
}

} // namespace

LcmBus::LcmBus(const LcmOptions &o) : url_(url_of(o)), lcm_(url_) {
    if (!lcm_.good())
        throw std::runtime_error("cannot open LCM on '" + (url_.empty() ? std::string("(default)") : url_) +
                                 "' (a udpm:// URL needs multicast on lo: see tools/satmd_tools/bus/lcm_netns.py)");
    rx_fd_ = udpm_direct_open(url_.c_str(), false);
    if (rx_fd_ < 0) {
        lcm_.subscribe(kChCmd, &LcmBus::on_cmd, this);
        lcm_.subscribe(kChStatus, &LcmBus::on_status, this);
    } else {
        rx_buf_.resize(65536);
    }
}

LcmBus::~LcmBus() {
    if (rx_fd_ >= 0) ::close(rx_fd_);
}

bool LcmBus::wait_controller(double wait_s) {
    const auto deadline = due_at(Clock::now(), wait_s);
    while (!have_status)
        if (!serve_until(deadline) && Clock::now() >= deadline) return false;
    return true;
}

bool LcmBus::serve_until(Clock::time_point deadline) {
    if (rx_fd_ >= 0) {
        for (;;) {
            if (take_one()) return true;
            if (errno_ != EAGAIN && errno_ != EWOULDBLOCK && errno_ != 0) return false;
            if (!(wait_fd(rx_fd_, deadline) & POLLIN)) return false;
        }
    }
    if (!(wait_fd(lcm_.getFileno(), deadline) & POLLIN)) return false;
    lcm_.handle();
    return true;
}

bool LcmBus::next_cmd(Clock::time_point deadline) {
    for (;;) {
        if (have_cmd) {
            have_cmd = false;
            return true;
        }
        if (Clock::now() >= deadline) return false;
        if (Clock::now() < spin_until)
            serve_until(Clock::now());
        else
            serve_until(deadline);
    }
}

void LcmBus::publish(const SensorFrame &f, int32_t flags) {
    const satmd::sensor_frame m = to_msg(f, flags);
    lcm_.publish(kChSensor, &m);
}

// Reads queued datagrams until one for us was handled (true) or none is left
// (false, errno_ = EAGAIN).
bool LcmBus::take_one() {
    for (;;) {
        sockaddr_in from{};
        socklen_t from_len = sizeof from;
        const ssize_t n = recvfrom(rx_fd_, rx_buf_.data(), rx_buf_.size() - 1, 0,
                                   reinterpret_cast<sockaddr *>(&from), &from_len);
        if (n < 0) {
            errno_ = errno;
            return false;
        }
        errno_ = 0;
        const char *ch = nullptr;
        const uint8_t *data = nullptr;
        uint32_t size = 0;
        bool fragment = false;
        if (!udpm_parse_short(rx_buf_.data(), static_cast<size_t>(n), &ch, &data, &size, &fragment)) {
            ++(fragment ? rx_foreign : rx_bad); // LC03: a fragment, never ours
            continue;
        }
        if (std::strcmp(ch, kChCmd) == 0) {
            if (cmd_from(from) && deliver(data, size, &LcmBus::on_cmd)) return true;
            continue;
        }
        if (std::strcmp(ch, kChStatus) == 0) {
            satmd::ctrl_status m;
            if (m.decode(data, 0, static_cast<int>(size)) < 0) {
                ++rx_bad;
                continue;
            }
            if (status_from(from, m)) {
                on_status(nullptr, std::string(), &m);
                return true;
            }
            continue;
        }
        ++rx_foreign;
    }
}

void LcmBus::hand_over(const Session &to, const char *why) {
    const double silent = cur_.commanded ? secs(cur_.last_cmd, Clock::now()) : 0.0;
    // a hand-over is from a controller that commanded: replacing a session that never sent
    // a command (a stray status heard first) hands nothing over. A session counts once it
    // commands (cmd_from), so that which status the rig happened to hear first changes
    // neither count.
    if (cur_.have) {
        if (cur_.commanded) {
            ++handovers;
            handover_max_silence_s = std::max(handover_max_silence_s, silent);
        }
        char a[INET_ADDRSTRLEN] = "?";
        inet_ntop(AF_INET, &to.addr.sin_addr, a, sizeof a);
        std::fprintf(stderr, "rig-emu: warning: lcm: controller session %llx (%s:%u) takes over from %llx: %s\n",
                     static_cast<unsigned long long>(to.id), a, static_cast<unsigned>(ntohs(to.addr.sin_port)),
                     static_cast<unsigned long long>(cur_.id), why);
    }
    cur_ = to;
    cur_.commanded = false;
    for (auto it = cand_.begin(); it != cand_.end(); ++it)
        if (same_addr(it->addr, to.addr)) {
            cand_.erase(it);
            break;
        }
}

// A status: the followed session's (true), a new session of the followed sender (hand-over,
// true) or another sender's (a candidate, counted, false).
bool LcmBus::status_from(const sockaddr_in &from, const satmd::ctrl_status &m) {
    const auto now = Clock::now();
    Session s;
    s.id = m.session_id;
    s.addr = from;
    s.have = true;
    s.seen = now;
    if (!cur_.have) {
        hand_over(s, "the first status");
        return true;
    }
    if (rx_fd_ < 0) { // liblcm's receive: no addresses to go by, only the ids
        if (m.session_id == cur_.id) {
            cur_.seen = now;
            return true;
        }
        ++status_wrong_sender;
        if (secs(cur_.seen, now) <= std::max(handover_s, 0.2)) return false;
        hand_over(s, "the followed session's statuses stopped");
        return true;
    }
    if (same_addr(from, cur_.addr)) {
        if (m.session_id != cur_.id) {
            hand_over(s, "its sender announced a new session (restarted)");
        } else {
            cur_.seen = now;
        }
        return true;
    }
    ++status_wrong_sender;
    for (Session &c : cand_)
        if (same_addr(c.addr, from)) {
            c = s;
            return false;
        }
    if (cand_.size() >= 8) cand_.erase(cand_.begin());
    cand_.push_back(s);
    return false;
}

// A command: from the followed session's sender (true), from a candidate that takes over
// (true), else counted and dropped (a command before any status too: no controller yet).
bool LcmBus::cmd_from(const sockaddr_in &from) {
    const auto now = Clock::now();
    if (cur_.have && same_addr(from, cur_.addr)) {
        if (!cur_.commanded) ++sessions;
        cur_.commanded = true;
        cur_.last_cmd = now;
        return true;
    }
    for (const Session &c : cand_) {
        if (!same_addr(c.addr, from)) continue;
        if (!cur_.commanded) {
            hand_over(c, "the followed session never sent a command (a stray status)");
        } else if (secs(cur_.last_cmd, now) > handover_s) {
            hand_over(c, "the followed session stopped commanding (a restarted controller)");
        } else {
            break;
        }
        ++sessions;
        cur_.commanded = true;
        cur_.last_cmd = now;
        return true;
    }
    ++cmds_wrong_sender;
    return false;
}

// Decodes one message of type M and hands it to `on`; false (counted) when it does not decode.
template <class M>
bool LcmBus::deliver(const uint8_t *data, uint32_t size, Handler<M> on) {
    M m;
    if (m.decode(data, 0, static_cast<int>(size)) < 0) {
        ++rx_bad;
        return false;
    }
    (this->*on)(nullptr, std::string(), &m);
    return true;
}

void LcmBus::on_cmd(const lcm::ReceiveBuffer *, const std::string &, const satmd::damper_cmd *m) {
    cmd = *m;
    cmd_rx = Clock::now();
    have_cmd = true;
    ++cmds_rx;
}

void LcmBus::on_status(const lcm::ReceiveBuffer *rbuf, const std::string &, const satmd::ctrl_status *m) {
    if (rbuf != nullptr && !status_from(sockaddr_in{}, *m)) return; // liblcm's receive: no address
    status = *m;
    have_status = true;
}

void LcmBus::add_status_counters(std::vector<std::pair<std::string, double>> &c) const {
    c.insert(c.end(), {{"commands_wrong_sender", static_cast<double>(cmds_wrong_sender)},
                       {"status_wrong_sender", static_cast<double>(status_wrong_sender)},
                       {"controller_sessions", static_cast<double>(sessions)},
                       {"controller_handovers", static_cast<double>(handovers)},
                       {"handover_max_silence_ms", handover_max_silence_s * 1e3}});
    if (!have_status) return;
    const satmd::ctrl_status &s = status;
    c.insert(c.end(), {{"ctrl_steps", static_cast<double>(s.step)},
                       {"ctrl_frames_received", static_cast<double>(s.frames_received)},
                       {"ctrl_frames_rejected_decode", static_cast<double>(s.frames_rejected_decode)},
                       {"ctrl_frames_rejected_nan", static_cast<double>(s.frames_rejected_nan)},
                       {"ctrl_frames_rejected_range", static_cast<double>(s.frames_rejected_range)},
                       {"ctrl_frames_rejected_stuck", static_cast<double>(s.frames_rejected_stuck)},
                       {"ctrl_frames_out_of_order", static_cast<double>(s.frames_out_of_order)},
                       {"ctrl_frames_skipped", static_cast<double>(s.frames_skipped)},
                       {"ctrl_frames_lost", static_cast<double>(s.frames_lost)},
                       {"ctrl_steps_missing", static_cast<double>(s.steps_missing)},
                       {"ctrl_switches", static_cast<double>(s.switches)},
                       {"ctrl_params_accepted", static_cast<double>(s.params_accepted)},
                       {"ctrl_params_rejected", static_cast<double>(s.params_rejected)},
                       {"ctrl_overruns", static_cast<double>(s.overruns)},
                       {"ctrl_exec_max_us", s.exec_max_us},
                       {"ctrl_jitter_p99_us", s.jitter_p99_us},
                       {"ctrl_jitter_max_us", s.jitter_max_us}});
}

Sink::Sink(lcm::LCM *bus, const std::string &log_path) : bus_(bus), path_(log_path) {
    if (!log_path.empty()) {
        log_ = std::make_unique<lcm::LogFile>(log_path, "w");
        if (!log_->good()) throw std::runtime_error("cannot write LCM log '" + log_path + "'");
    }
}

void Sink::write(const char *channel, int n) {
    lcm::LogEvent ev;
    ev.eventnum = events_++;
    ev.timestamp = rt_wall_utime();
    ev.channel = channel;
    ev.datalen = n;
    ev.data = buf_.data();
    if (log_->writeEvent(&ev) != 0) fail("write failed");
}

void Sink::fail(const char *what) const {
    throw std::runtime_error("--lcm-log " + path_ + ": " + what + ": " + std::strerror(errno) +
                             " (the log is incomplete)");
}

namespace {
// on the disk (a device or a pipe that cannot be synced counts as written)
bool synced(std::FILE *f) { return ::fsync(::fileno(f)) == 0 || errno == EINVAL || errno == EROFS; }
} // namespace

void Sink::close() {
    if (!log_) return;
    std::FILE *f = log_->getFilePtr();
    const bool ok = std::fflush(f) == 0 && !std::ferror(f) && synced(f);
    const int e = errno;
    log_.reset();
    errno = e;
    if (!ok) fail("write failed");
}

} // namespace satmd::emu
