"""ancf.Rig (the Python rig client) against the real firmware on a simulated ATmega328P:
firmware/sim/nano_sim runs the sketch built for the Nano in simavr, in real time, with its
UART on a pseudo-terminal, and logs the board's outputs (Timer1 counts on D9/D10, valves).

Every check is read on the board's side too, from that log or from the board's own status
after a new handshake: set/status/vent round trips, the heartbeat keeping the firmware's
watchdog fed while Python sleeps 2 s between calls, a dead board (the simulator killed or
frozen) raising RigError within rig.detection_bound_s, and Ctrl-C (SIGINT to a Python
process with a Rig open and pressures set) venting: the outputs drop to zero at once and
the board records no watchdog trip, so the vent came from the host.

Run by scripts/test-python.sh when scripts/test-firmware.sh has built the simulator and the
sketch (ANCF_NANO_SIM, ANCF_NANO_ELF); skipped, with the reason, otherwise.
"""

import os
import signal
import subprocess
import sys
import threading
import time

import numpy as np
import pytest

import ancf

SIM = os.environ.get("ANCF_NANO_SIM", "")
ELF = os.environ.get("ANCF_NANO_ELF", "")
if not (os.path.isfile(SIM) and os.path.isfile(ELF)):
    pytest.skip(
        "ANCF_NANO_SIM / ANCF_NANO_ELF not set to the simavr harness and the Nano build "
        "(scripts/test-firmware.sh builds them; scripts/test-python.sh passes them)",
        allow_module_level=True,
    )

# Generous reply timeout: the simulation may run slower than real time on a busy machine
# (as the shell harness's --reply-timeout-ms 500). The pty does not reset the board.
LINK = dict(boot_wait_ms=0, reply_timeout_ms=500)
# Scheduling slack on a loaded machine, s.
SLACK = 0.3


def counts(kpa):
    """Setpoint counts on D9/D10 for a pressure with ancf_config.h's default calibration
    (ITV1050, 900 kPa at 5 V, unity drive): round(kPa / 900 * 4096)."""
    return int(kpa / 900 * 4096 + 0.5)


class Sim:
    """One simulator process and its log, read as it comes (wall time of each line kept)."""

    def __init__(self, seconds=90):
        self.proc = subprocess.Popen(
            [SIM, ELF, str(seconds)],
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            text=True,
        )
        self.lines = []  # (wall time, fields)
        self.lock = threading.Lock()
        self.reader = threading.Thread(target=self._read, daemon=True)
        self.reader.start()
        t = time.monotonic()
        while self.pty is None:
            assert time.monotonic() < t + 10, f"no pty from the simulator: {self.lines}"
            assert self.proc.poll() is None, f"the simulator ended: {self.lines}"
            time.sleep(0.02)

    def _read(self):
        for line in self.proc.stdout:
            with self.lock:
                self.lines.append((time.monotonic(), line.split()))

    @property
    def pty(self):
        with self.lock:
            for _, f in self.lines:
                if f and f[0] == "pty":
                    return f[1]
        return None

    def outs(self, since=0.0):
        """(wall time, sim ms, D9 counts, D10 counts, valves) of every output change."""
        with self.lock:
            return [
                (w, int(f[1]), int(f[2]), int(f[3]), int(f[4], 16))
                for w, f in self.lines
                if f and f[0] == "out" and w >= since
            ]

    def wait_out(self, pred, since=0.0, timeout=5.0):
        """The first output change after `since` (wall time) that satisfies pred."""
        t = time.monotonic()
        while time.monotonic() < t + timeout:
            for o in self.outs(since):
                if pred(o):
                    return o
            time.sleep(0.01)
        raise AssertionError(f"no such output within {timeout} s: {self.outs(since)[-5:]}")

    def stop(self):
        if self.proc.poll() is None:
            self.proc.kill()
        self.proc.wait()


@pytest.fixture
def sim():
    s = Sim()
    yield s
    s.stop()


def test_round_trips_reach_the_firmware_outputs(sim):
    with ancf.Rig.open(sim.pty, **LINK) as rig:
        info = rig.info
        assert info.firmware == "1.0.0"
        assert info.sections == 2 and info.max_kpa == 200.0 and info.watchdog_ms == 500
        assert info.link == sim.pty
        t = time.monotonic()
        np.testing.assert_array_equal(rig.set_pressures([150.0, -100.0]), [150.0, -100.0])
        st = rig.status()
        np.testing.assert_array_equal(st.targets_kpa, [150.0, -100.0])
        assert st.armed and not st.vented and st.watchdog_trips == 0
        # On the board: D9 and D10 drive the regulators to 150 and 100 kPa, through
        # section 1's chamber-1 valve and section 2's chamber-2 valve (bits 0 and 3).
        sim.wait_out(lambda o: o[2:] == (counts(150), counts(100), 0b1001), since=t)
        np.testing.assert_array_equal(rig.status().outputs_kpa, [150.0, 100.0])
        # Within the host's limits, the board's 0.1 kPa steps.
        np.testing.assert_array_equal(rig.set_pressures([12.34, 0.0]), [12.3, 0.0])
        sim.wait_out(lambda o: o[2] == counts(12.3) and o[3] == 0, since=t)
        with pytest.raises(ValueError, match="nothing was sent"):
            rig.set_pressures([200.5, 0.0])
        t = time.monotonic()
        rig.vent()
        st = rig.status()
        assert st.vented and st.armed
        np.testing.assert_array_equal(st.targets_kpa, [0.0, 0.0])
        sim.wait_out(lambda o: o[2] == 0 and o[3] == 0, since=t)


def test_the_watchdog_never_trips_while_python_sleeps(sim):
    with ancf.Rig.open(sim.pty, **LINK) as rig:
        rig.set_pressures([120.0, 0.0])
        on = sim.wait_out(lambda o: o[2] == counts(120))
        for _ in range(2):
            time.sleep(2)
            st = rig.status()
            assert st.armed, "the firmware's watchdog tripped"
            assert st.watchdog_trips == 0
            np.testing.assert_array_equal(st.targets_kpa, [120.0, 0.0])
        # The output never dropped in the 4 s (the log has every change).
        assert [o for o in sim.outs(on[0]) if o[2] != counts(120)] == []
        assert not rig.failed


@pytest.mark.parametrize("how", ["killed", "frozen"])
def test_a_dead_board_raises_within_the_bound(sim, how):
    rig = ancf.Rig.open(sim.pty, **LINK)
    bound = rig.detection_bound_s
    assert bound == pytest.approx(0.125 + 3 * 0.5)
    rig.set_pressures([80.0, 0.0])
    rig.status()  # the board's last answer is now
    t0 = time.monotonic()
    if how == "killed":
        sim.stop()  # the port goes away
    else:
        sim.proc.send_signal(signal.SIGSTOP)  # the port stays, nothing answers
    try:
        while not rig.failed and time.monotonic() < t0 + 5:
            time.sleep(0.005)
        took = time.monotonic() - t0
        assert rig.failed, "a dead board was never detected"
        assert took <= bound + SLACK, (how, took, bound)
        print(f"{how}: detected after {took * 1e3:.0f} ms (bound {bound * 1e3:.0f} ms)")
        t = time.monotonic()
        with pytest.raises(ancf.RigError, match="has failed"):
            rig.status()
        with pytest.raises(ancf.RigError):
            rig.set_pressures([0.0, 0.0])
        assert time.monotonic() - t < 0.05, "a failed rig raises at once"
    finally:
        if how == "frozen":
            sim.proc.send_signal(signal.SIGCONT)


# A script with a Rig open and pressures set, then asleep: in a with block, or bare (the
# interpreter's teardown drops the rig, which vents).
CTRL_C_CHILD = """
import sys, time
import ancf
port, mode = sys.argv[1], sys.argv[2]
rig = ancf.Rig.open(port, boot_wait_ms=0, reply_timeout_ms=500)
if mode == "with":
    with rig:
        rig.set_pressures([150.0, -100.0])
        print("ready", flush=True)
        time.sleep(60)
else:
    rig.set_pressures([150.0, -100.0])
    print("ready", flush=True)
    time.sleep(60)
"""


@pytest.mark.parametrize("mode", ["with", "bare"])
def test_ctrl_c_vents_the_firmware(sim, mode):
    child = subprocess.Popen(
        [sys.executable, "-c", CTRL_C_CHILD, sim.pty, mode],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        assert child.stdout.readline().strip() == "ready", child.stderr.read()
        on = sim.wait_out(lambda o: o[2:] == (counts(150), counts(100), 0b1001))
        time.sleep(1.0)  # held (the heartbeat feeds the watchdog)
        assert [o for o in sim.outs(on[0]) if o[2] == 0] == []
        t0 = time.monotonic()
        child.send_signal(signal.SIGINT)
        _, err = child.communicate(timeout=10)
    finally:
        if child.poll() is None:
            child.kill()
    assert "KeyboardInterrupt" in err, err
    assert child.returncode == -signal.SIGINT, (child.returncode, err)
    # On the board: both regulator setpoints to zero right after the signal, sooner than
    # the 500 ms watchdog could have (375 ms at the earliest after the last heartbeat).
    vent = sim.wait_out(lambda o: o[2] == 0 and o[3] == 0, since=t0 - 0.01)
    took = vent[0] - t0
    print(f"Ctrl-C ({mode}): outputs zero {took * 1e3:.0f} ms after SIGINT")
    assert took < 0.375 + SLACK, took
    # And the board says so itself: a new session reports no watchdog vent before it, and
    # no trip since power-up: the host vented.
    with ancf.Rig.open(sim.pty, **LINK) as rig:
        assert "watchdog-vented" not in rig.info.faults_before, rig.info.faults_before
        st = rig.status()
        assert st.watchdog_trips == 0 and st.vented


def test_a_killed_host_is_vented_by_the_watchdog_and_reported(sim):
    # The counter-check of the Ctrl-C test: with no vent from the host (SIGKILL), the same
    # board state shows the watchdog's vent, so that test tells the two apart.
    child = subprocess.Popen(
        [sys.executable, "-c", CTRL_C_CHILD, sim.pty, "bare"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        assert child.stdout.readline().strip() == "ready", child.stderr.read()
        sim.wait_out(lambda o: o[2:] == (counts(150), counts(100), 0b1001))
        t0 = time.monotonic()
        child.kill()
        child.wait()
    finally:
        if child.poll() is None:
            child.kill()
    vent = sim.wait_out(lambda o: o[2] == 0 and o[3] == 0, since=t0 - 0.01)
    assert vent[0] - t0 <= 0.5 + SLACK
    with ancf.Rig.open(sim.pty, **LINK) as rig:
        assert "watchdog-vented" in rig.info.faults_before, rig.info.faults_before
        assert rig.status().watchdog_trips == 1
