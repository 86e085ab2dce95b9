"""One QCQP solve from Python (gaitsynth.solve_qcqp, gaitsynth.QcqpSolver), cross-checked with `gaitsynth qcqp`."""
import json
import os
import tempfile
import unittest

import numpy as np

import gaitsynth as gs
from gaitsynth_testing import CONFIG, run_tool_json


def state_after_forward_push():
    # left support, 0.1 s into the step, CoM moving forward fast (after a forward push)
    return gs.QcqpState(support_leg=gs.SupportLeg.LEFT, t_e=0.1, c_x=0.0, c_y=0.02, cdot_x=0.45, cdot_y=-0.05,
                        p_x=0.01, p_y=0.0, swing_x=-0.08, swing_y=-0.206, s_x_ref=0.1, s_y_ref=-0.206, T_ref=0.7)


class QcqpTest(unittest.TestCase):
    def solve_with_tool(self, st, extra=()):
        doc = {"support_leg": "left" if st.support_leg == gs.SupportLeg.LEFT else "right", "elapsed_time": st.t_e,
               "com_position": [st.c_x, st.c_y], "com_velocity": [st.cdot_x, st.cdot_y], "cop": [st.p_x, st.p_y],
               "swing_foot": [st.swing_x, st.swing_y], "s_x_ref": st.s_x_ref, "s_y_ref": st.s_y_ref,
               "T_ref": st.T_ref}
        with tempfile.TemporaryDirectory() as tmp:
            path = os.path.join(tmp, "state.json")
            with open(path, "w") as f:
                json.dump(doc, f)
            return run_tool_json(["qcqp", "--state", path, "--json"] + list(extra))

    def test_solve_matches_the_qcqp_tool(self):
        # the exact solver is deterministic (SLSQP has a wall-time budget); both bilinear forms
        for form, options in (("true", gs.QcqpOptions()),
                              ("linearized", gs.QcqpOptions(bilinear_form=gs.BilinearForm.LINEARIZED))):
            st = state_after_forward_push()
            x, summary = gs.solve_qcqp(st, options)
            js = self.solve_with_tool(st, ["--form", form])
            self.assertEqual(js["form"], form)
            # the tool prints 12 significant digits
            for k in ("s_x", "s_y", "t_ch", "t_sh", "p_x", "p_y"):
                self.assertAlmostEqual(getattr(x, k), js["X"][k], delta=1e-10 * max(1.0, abs(js["X"][k])), msg=k)
            self.assertAlmostEqual(x.T, js["T"], delta=1e-10)
            self.assertAlmostEqual(summary.cost, js["cost"], delta=1e-10 * abs(js["cost"]))
            self.assertEqual(summary.termination, js["termination"])
            self.assertEqual(summary.active_constraints, js["active_constraints"])
            self.assertTrue(summary.usable)

    def test_forward_push_lengthens_the_step(self):
        x, summary = gs.solve_qcqp(state_after_forward_push())
        self.assertEqual(summary.termination, "converged")
        self.assertGreater(x.s_x, 0.1 + 0.03)
        np.testing.assert_allclose(x.X, [x.s_x, x.s_y, x.t_ch, x.t_sh, x.p_x, x.p_y])

    def test_random_states_give_feasible_solutions(self):
        o = gs.QcqpOptions()
        rng = np.random.default_rng(7)
        solver = gs.QcqpSolver(o)
        for _ in range(200):
            left = rng.random() < 0.5
            st = gs.QcqpState(support_leg=gs.SupportLeg.LEFT if left else gs.SupportLeg.RIGHT,
                              t_e=rng.uniform(0.0, 0.6), c_x=rng.uniform(-0.05, 0.05),
                              c_y=rng.uniform(-0.05, 0.05), cdot_x=rng.uniform(-0.4, 0.6),
                              cdot_y=rng.uniform(-0.4, 0.4), s_y_ref=-0.206 if left else 0.206)
            solver.reset_warm_start()
            x, summary = solver.solve(st)
            self.assertTrue(np.all(np.isfinite(x.X)))
            # eq. (14) holds for every output; bounds of Table V
            self.assertAlmostEqual(x.t_ch ** 2 - x.t_sh ** 2, 1.0, delta=1e-9)
            self.assertTrue(o.s_x_min - 1e-12 <= x.s_x <= o.s_x_max + 1e-12)
            self.assertTrue(o.s_y_abs_min - 1e-12 <= abs(x.s_y) <= o.s_y_abs_max + 1e-12)
            self.assertEqual(x.s_y < 0, left)
            self.assertTrue(o.p_x_min - 1e-12 <= x.p_x <= o.p_x_max + 1e-12)
            self.assertTrue(o.T_min - 1e-9 <= x.T <= o.T_max + 1e-9)
            self.assertAlmostEqual(x.T, st.t_e + x.delta_T, delta=1e-12)
            # an independent method: SLSQP never finds a lower cost than the exact search (README: 1e-9 relative)
            sqp, sqp_summary = gs.solve_qcqp(st, gs.QcqpOptions(solver=gs.QcqpSolverType.SQP, sqp_max_time=1.0))
            if sqp_summary.usable and sqp_summary.max_constraint_violation < 1e-9:
                self.assertLessEqual(summary.cost, sqp_summary.cost * (1 + 1e-9) + 1e-9)

    def test_config_file_options_are_used(self):
        cfg = gs.load_planner_config(CONFIG)
        self.assertEqual(cfg.robot_name, "COMAN+")
        self.assertAlmostEqual(cfg.qcqp.z_c, 0.89)
        self.assertAlmostEqual(cfg.qcqp.T_max, 1.2)
        st = state_after_forward_push()
        x, _ = gs.solve_qcqp(st, cfg.qcqp)
        js = self.solve_with_tool(st, ["--config", CONFIG])
        self.assertAlmostEqual(x.s_x, js["X"]["s_x"], delta=1e-10)
        # nested options are references: a change sticks
        cfg.qcqp.T_max = 1.0
        self.assertEqual(cfg.qcqp.T_max, 1.0)

    def test_invalid_options_raise_error_naming_the_field(self):
        o = gs.QcqpOptions(T_max=-1.0)
        with self.assertRaises(gs.Error) as cm:
            gs.QcqpSolver(o)
        self.assertIn("T_max", str(cm.exception))
        with self.assertRaises(gs.Error) as cm:
            o.validate()
        self.assertIn("T_max", str(cm.exception))
        with self.assertRaises(AttributeError):
            gs.QcqpState(no_such_field=1.0)
        with self.assertRaises(gs.Error) as cm:
            gs.parse_planner_config("planner { qcqp_period_s: -1 }", "bad.pbtxt")
        self.assertIn("bad.pbtxt", str(cm.exception))

    def test_non_finite_state_gives_a_fallback_not_an_exception(self):
        st = state_after_forward_push()
        st.cdot_x = float("nan")
        x, summary = gs.solve_qcqp(st)
        self.assertFalse(summary.usable)
        self.assertEqual(summary.termination, "invalid_state")
        self.assertTrue(np.all(np.isfinite(x.X)))


if __name__ == "__main__":
    unittest.main()
