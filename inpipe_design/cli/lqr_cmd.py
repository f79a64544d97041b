"""``inpipe lqr``: the LQR stabilizer on the linearized stabilizing states (paper eqs 19-24)."""

from __future__ import annotations

import math

from inpipe_design.cli.common import (
    ConfigArg,
    DebugOpt,
    JsonOpt,
    NoCacheOpt,
    OutOpt,
    SetOpt,
    emit,
    guarded,
    load,
    run_chain,
)
from inpipe_design.cli.render import steps_text

__all__ = ["lqr"]


def _matrix_text(name: str, matrix) -> str:
    import numpy as np

    rows = np.atleast_2d(np.asarray(matrix, float))
    body = "\n".join("    [" + "  ".join(f"{v:11.5g}" for v in row) + "]" for row in rows)
    return f"{name} =\n{body}"


def _factor(value: float) -> str:
    return "inf" if math.isinf(value) else f"{value:.3g}"


def lqr(config: ConfigArg = None, set_: SetOpt = None, as_json: JsonOpt = False, out: OutOpt = None,
        no_cache: NoCacheOpt = False, debug: DebugOpt = False) -> None:
    """LQR gain K = R^-1 B2^T P from the Riccati equation, closed-loop eigenvalues and per-input loop margins."""
    with guarded(debug):
        cfg = load(config, set_, out=out)
        result = run_chain(cfg, "lqr", no_cache=no_cache, figures=("lqr",) if out else ())["lqr"]
        document = {"design": cfg.name, **result.to_json()}

        def text() -> str:
            s = result.summary
            eig = ", ".join(f"{re:.4g}{im:+.4g}j" for re, im in s["closed_loop_eigenvalues"])
            lines = [
                f"LQR stabilizer of '{cfg.name}' on x2 = [phi, phidot, psi, psidot], u = [tau1, tau2, tau3]",
                "",
                steps_text(result.steps),
                "",
                _matrix_text("A2", s["A2"]),
                _matrix_text("B2", s["B2"]),
                _matrix_text("K [N*m/rad, N*m*s/rad]", s["K"]),
                f"closed-loop eigenvalues: {eig}",
            ]
            lines.append(f"sampled loop (ZOH at {s['sample_time_s'] * 1e3:.4g} ms, computation delay "
                         f"{s['computation_delay_samples']} sample(s)): spectral radius "
                         f"{s['sampled_spectral_radius']:.3g}")
            for lm, cont in zip(s["loop_margins"], s["continuous_loop_margins"] or s["loop_margins"], strict=True):
                lines.append(f"input {lm['input']}: phase margin {lm['phase_margin_deg']:.1f} deg, gain margin "
                             f"x{lm['gain_margin_lower']:.3g} .. x{_factor(lm['gain_margin_upper'])}"
                             + (f" (sampled; continuous, information only: {cont['phase_margin_deg']:.1f} deg, "
                                f"x{cont['gain_margin_lower']:.3g} .. x{_factor(cont['gain_margin_upper'])})"
                                if lm.get("sampled") else ""))
            return "\n".join(lines)

        emit([result], document=document, as_json=as_json, out=out, json_name="lqr.json",
             text=text, config=cfg)
