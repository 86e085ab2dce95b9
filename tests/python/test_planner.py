"""The planner tick from Python (gaitsynth.Planner), closed around an exact LIP written in NumPy."""
import math
import unittest

import numpy as np

import gaitsynth as gs
from gaitsynth_testing import CONFIG, MODEL


def lip_step(c, cdot, p, a, omega, dt):
    """Closed form of c'' = omega^2 (c - p) + a over dt (constant p, a), per axis."""
    q = p - a / omega ** 2
    ch, sh = math.cosh(omega * dt), math.sinh(omega * dt)
    return q + (c - q) * ch + cdot / omega * sh, (c - q) * omega * sh + cdot * ch


class PlannerTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.options = gs.load_planner_config(CONFIG)
        cls.model = gs.load_model(MODEL)

    def walk(self, planner, seconds, push=None, dt=0.002):
        """Ticks the planner at 500 Hz on the LIP; push = (force_x, force_y, onset, duration)."""
        ref = planner.reference_state_at(0.0)
        c, cdot, cop = np.array(ref.com_position), np.array(ref.com_velocity), np.array(ref.cop)
        mass, omega = self.options.robot.mass, planner.omega
        outs = []
        for i in range(int(round(seconds / dt))):
            t = i * dt
            out = planner.tick(t, c, cdot, cop)
            outs.append(out)
            cop = np.array(out.cop_reference)
            a = np.zeros(2)
            if push is not None and push[2] - 1e-9 <= t < push[2] + push[3] - 1e-9:
                a = np.array(push[:2]) / mass
            for k in range(2):
                c[k], cdot[k] = lip_step(c[k], cdot[k], cop[k], a[k], omega, dt)
        return outs, c, cdot

    def test_on_the_reference_the_planner_keeps_the_nominal_steps(self):
        planner = gs.Planner(self.options, self.model)
        self.assertAlmostEqual(planner.omega, math.sqrt(9.81 / 0.89), places=12)  # eq. (1)
        outs, c, _ = self.walk(planner, 2.8)
        self.assertTrue(all(o.status == "ok" for o in outs))
        last = outs[-1]
        self.assertEqual(last.step_index, 3)
        self.assertEqual(sum(o.step_switched for o in outs), 3)
        # the reference gait is a fixed point of the QCQP (README); 1 mm is ~10x the drift measured here
        for o in outs:
            self.assertAlmostEqual(o.step.s_x, 0.1, delta=1e-3)
            self.assertAlmostEqual(abs(o.step.s_y), 0.206, delta=1e-3)
            self.assertAlmostEqual(o.step.T, 0.7, delta=1e-3)
            self.assertTrue(np.all(np.isfinite(o.swing_foot_position)))
            self.assertGreaterEqual(o.swing_foot_position[2], 0.0)
        np.testing.assert_allclose(last.support_foot, planner.reference_state_at(2.799).support_foot, atol=2e-3)
        # a swing foot reached the clearance height of Sec. V (l_h = 0.07 m) within 2 cm
        self.assertAlmostEqual(max(o.swing_foot_position[2] for o in outs), 0.07, delta=0.02)

    def test_forward_push_lengthens_the_next_step(self):
        planner = gs.Planner(self.options, self.model)
        # half of Sec. V.A's first push, at the start of the 4th step (left support)
        outs, c, cdot = self.walk(planner, 3.5, push=(150.0, 112.5, 2.1, 0.1))
        before = [o for o in outs if o.t < 2.1]
        during = [o for o in outs if 2.1 <= o.t < 2.8]
        self.assertLess(max(o.step.s_x for o in before), 0.101)
        # measured: s_x goes to the Table V bound 0.2 m
        self.assertGreater(max(o.step.s_x for o in during), 0.15)
        self.assertLessEqual(max(o.step.s_x for o in during), self.options.qcqp.s_x_max + 1e-12)
        self.assertTrue(np.all(np.isfinite(c)) and np.all(np.isfinite(cdot)))
        self.assertTrue(all(o.status == "ok" for o in outs))

    def test_push_anticipation_estimates_the_push_and_solves_at_once(self):
        options = gs.load_planner_config(CONFIG)
        options.planner.push_anticipation_s = 0.1
        planner = gs.Planner(options, self.model)
        outs, _, _ = self.walk(planner, 2.6, push=(150.0, 112.5, 2.3, 0.1))
        mass = options.robot.mass
        pushed = [o for o in outs if 2.3 + 0.003 < o.t < 2.4]
        quiet = [o for o in outs if o.t < 2.3 or o.t > 2.403]
        # the force over the mass from the second pushed tick on (planner.h ObservePush), 0 elsewhere
        for o in pushed:
            np.testing.assert_allclose(o.push_acceleration, [150.0 / mass, 112.5 / mass], atol=1e-9)
        self.assertTrue(all(not np.any(o.push_acceleration) for o in quiet))
        # the solve on detection (not 0.05 s later)
        first = next(o for o in outs if np.any(o.push_acceleration))
        self.assertTrue(first.solved)
        np.testing.assert_array_equal(first.push_acceleration_at_solve, first.push_acceleration)

    def test_late_retiming_lands_an_apex_push_earlier(self):
        # 380 N toward the swing foot at the 4th step's apex (the Fig. 9 270 deg mid-swing cell, docs/capture_aware.md)
        options = gs.load_planner_config(CONFIG)
        options.qcqp.capture_constraint = True
        options.planner.push_anticipation_s = 0.1
        options.planner.retime_on_capture_loss = True
        planner = gs.Planner(options, self.model)
        outs, _, _ = self.walk(planner, 3.5, push=(0.0, -380.0, 2.45, 0.1))
        retimed = [o for o in outs if o.swing_retimed]
        self.assertEqual(len(retimed), 1)
        self.assertEqual(outs[-1].num_retimes, 1)
        self.assertEqual(retimed[0].step_index, 3)
        descending = [o for o in outs if o.swing_descending and o.swing_state == "swinging"]
        self.assertTrue(all(o.swing_foot_position[2] >= 0.0 for o in descending))
        # Table V's swing velocity limits hold at every tick of the descent (left support: the right foot)
        self.assertTrue(all(-0.75 <= o.swing_foot_velocity[0] <= 1.5 for o in descending))
        self.assertTrue(all(-1.0 <= o.swing_foot_velocity[1] <= 1.0 for o in descending))
        # without it, no re-timing; and the option needs the capture-aware QCQP
        options.qcqp.capture_constraint = False
        with self.assertRaises(gs.Error) as cm:
            gs.Planner(options, self.model)
        self.assertIn("retime_on_capture_loss", str(cm.exception))

    def test_bad_ticks_are_rejected_and_the_output_held(self):
        planner = gs.Planner(self.options, self.model)
        ref = planner.reference_state_at(0.0)
        good = planner.tick(0.0, ref.com_position, ref.com_velocity, ref.cop)
        self.assertEqual(good.status, "ok")
        nan_time = planner.tick(float("nan"), ref.com_position, ref.com_velocity, ref.cop)
        self.assertEqual(nan_time.status, "rejected_non_finite")
        self.assertTrue(nan_time.input_rejected)
        np.testing.assert_array_equal(nan_time.cop_reference, good.cop_reference)
        planner.tick(0.002, ref.com_position, ref.com_velocity, ref.cop)
        backwards = planner.tick(0.001, ref.com_position, ref.com_velocity, ref.cop)
        self.assertEqual(backwards.status, "rejected_time")
        self.assertEqual(backwards.num_rejected, 2)

    def test_nan_com_sample_is_predicted_and_reported(self):
        planner = gs.Planner(self.options, self.model)
        ref = planner.reference_state_at(0.0)
        planner.tick(0.0, ref.com_position, ref.com_velocity, ref.cop)
        out = planner.tick(0.002, [float("nan"), 0.0], ref.com_velocity, ref.cop)
        self.assertEqual(out.status, "fault_compensated")
        self.assertIn("non_finite_com", out.fault_names)
        self.assertTrue(out.com_predicted)
        self.assertTrue(np.all(np.isfinite(out.com_position_used)))
        self.assertTrue(np.all(np.isfinite(out.cop_reference)))
        self.assertNotEqual(out.faults_seen, 0)
        clean = planner.tick(0.004, ref.com_position, ref.com_velocity, ref.cop)
        self.assertEqual(clean.fault_names, [])

    def test_invalid_options_raise_error_naming_the_field(self):
        bad = gs.load_planner_config(CONFIG)
        bad.planner.qcqp_period_s = -1.0
        with self.assertRaises(gs.Error) as cm:
            gs.Planner(bad, self.model)
        self.assertIn("qcqp_period_s", str(cm.exception))


if __name__ == "__main__":
    unittest.main()
