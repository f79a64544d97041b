"""Generate the numeric model as Python source: scalar (``math``) and batch (``numpy``) functions.

Each function evaluates the derivation's stages in order, with common-subexpression elimination per
stage (``sympy.cse``); earlier stages' results are plain local variables of later ones. The generated
module needs only ``math`` and ``numpy``, so loading it from the cache does not import sympy.

The closed loop's right-hand side has its own batch functions, ``motion_batch`` and ``motion_slip_batch``
(:func:`_pruned_function`): only what it reads (M, F at zero wheel torque, the wheel Jacobian J and the arm
slopes dbeta/dq; the slip Jacobian J_c in the ``slip`` variant, for the lateral friction), every stage
assignment those outputs do not need left out (the spring energy's Hessian, the convective wheel terms, J_c),
and one common-subexpression elimination over all stages at once (the stages repeat many products, l sin beta_i,
r_O + l sin beta_i, ...): about half the operations of ``dynamics_batch`` (docs/sweeps.md).
"""

from __future__ import annotations

import sympy as sp
from sympy.printing.c import C99CodePrinter
from sympy.printing.numpy import NumPyPrinter
from sympy.printing.precedence import PRECEDENCE
from sympy.printing.pycode import PythonCodePrinter

from inpipe_design.dynamics.derivation import Derivation
from inpipe_design.dynamics.symbols import (
    ARM_ANGLES,
    ARM_TRIG,
    AXIAL_FORCE,
    COORDINATES,
    N_WHEELS,
    PARAMETERS,
    RATES,
    TORQUES,
    TRIG,
)

__all__ = ["generate_source", "symbolic_texts", "GENERATED_FUNCTIONS"]

#: Functions of the generated module; ``motion`` and ``motion_slip`` have a batch variant only.
GENERATED_FUNCTIONS = ("wall", "dynamics", "linear", "motion", "motion_slip")
_PARAMS = ", ".join(s.name for s in PARAMETERS.values())


class _Regrouping:
    """Printing of an expression whose ``scalars`` (the parameters and what depends on them only) are plain
    numbers with as few array operations as it can, for the pruned batch functions (numpy and C alike).

    Python evaluates ``a*b*c`` and ``a + b + c`` from the left, one array operation per operator once an array
    is in: a product prints its numeric and scalar factors first as one parenthesized factor (one array
    operation instead of one per factor), a sum its scalar terms first as one term, negative terms as
    subtractions (``a - b*c``, not ``-b*c + a`` whose unary minus is an array operation), a reciprocal as a
    division and a numeric constant (sqrt(3)) as its float, not a ``numpy.sqrt`` call per evaluation. The value
    is the same expression's, only the rounding of the regrouped operations differs. The C kernels print the
    same grouping, so that they round as the numpy code does but for the library functions.
    """

    scalars: set

    def _scalar(self, expr) -> bool:
        return expr.free_symbols <= self.scalars

    def _print_Pow(self, expr, rational=False):
        if expr.is_number and not expr.is_Rational:
            return repr(float(expr.evalf(30)))
        if expr.exp == -1:
            return f"1/{self.parenthesize(expr.base, PRECEDENCE['Pow'])}"
        return super()._print_Pow(expr, rational=rational)

    def _print_Mul(self, expr):
        coefficient, factors = expr.as_coeff_mul()
        if coefficient < 0:
            return f"-{self.parenthesize(-expr, PRECEDENCE['Mul'])}"
        scalar = [f for f in factors if self._scalar(f)]
        array = [f for f in factors if not self._scalar(f)]
        if not array or (not scalar and coefficient == 1):
            return super()._print_Mul(expr)
        numerator = [f for f in array if not (f.is_Pow and f.exp == -1)]
        denominator = [f.base for f in array if f.is_Pow and f.exp == -1]
        lead = sp.Mul(coefficient, *scalar)
        parts = [] if lead == 1 else [self.parenthesize(lead, PRECEDENCE["Atom"] + 1)]
        parts += [self.parenthesize(f, PRECEDENCE["Mul"]) for f in numerator]
        text = "*".join(parts) if parts else "1"
        for f in denominator:
            text += f"/{self.parenthesize(f, PRECEDENCE['Mul'])}"
        return text

    def _print_Add(self, expr, order=None):
        terms = list(self._as_ordered_terms(expr, order=order))
        scalar = [t for t in terms if self._scalar(t)]
        array = [t for t in terms if not self._scalar(t)]
        if not array:
            return super()._print_Add(expr, order=order)
        positive = [t for t in array if not t.could_extract_minus_sign()]
        negative = [-t for t in array if t.could_extract_minus_sign()]
        if scalar:
            text = self.parenthesize(sp.Add(*scalar), PRECEDENCE["Atom"] + 1)
        elif positive:
            text = self.parenthesize(positive.pop(0), PRECEDENCE["Add"])
        else:
            text = f"-{self.parenthesize(negative.pop(0), PRECEDENCE['Mul'])}"
        for t in positive:
            text += f" + {self.parenthesize(t, PRECEDENCE['Add'])}"
        for t in negative:
            text += f" - {self.parenthesize(t, PRECEDENCE['Add'])}"
        return text


class _ArrayPrinter(_Regrouping, NumPyPrinter):
    """NumPy printer of the pruned batch functions (:class:`_Regrouping`)."""

    def __init__(self, scalars):
        super().__init__({"fully_qualified_modules": True})
        self.scalars = set(scalars)


class _CPrinter(_Regrouping, C99CodePrinter):
    """C99 printer of the compiled kernels (:class:`_Regrouping`): the same grouping as :class:`_ArrayPrinter`;
    a square as a product and a square root (or its reciprocal) as ``sqrt``, as numpy evaluates them."""

    def __init__(self, scalars):
        super().__init__()
        self.scalars = set(scalars)

    def _print_Pow(self, expr, rational=False):
        if not (expr.is_number and not expr.is_Rational) and expr.exp != -1:
            base = self.parenthesize(expr.base, PRECEDENCE["Mul"] + 1)
            if expr.exp == 2:
                return f"({base}*{base})"
            if expr.exp == sp.Rational(1, 2):
                return f"sqrt({self._print(expr.base)})"
            if expr.exp == sp.Rational(-1, 2):
                return f"(1.0/sqrt({self._print(expr.base)}))"
        return super()._print_Pow(expr, rational=rational)


def _printers():
    return {"scalar": PythonCodePrinter({"fully_qualified_modules": True}),
            "batch": NumPyPrinter({"fully_qualified_modules": True})}


def _emit(printer, assignments, outputs, indent="    "):
    """Lines for ``assignments`` (list of (symbol, expr)) and a return of ``outputs``, with cse."""
    lines = []
    symbols = [s for s, _ in assignments]
    exprs = [e for _, e in assignments] + list(outputs)
    counter = iter(sp.numbered_symbols("_c"))
    replacements, reduced = sp.cse(exprs, symbols=counter, optimizations=None, order="none")
    for sym, expr in replacements:
        lines.append(f"{indent}{sym.name} = {printer.doprint(expr)}")
    for sym, expr in zip(symbols, reduced[: len(symbols)], strict=True):
        lines.append(f"{indent}{sym.name} = {printer.doprint(expr)}")
    returned = ", ".join(printer.doprint(e) for e in reduced[len(symbols):])
    lines.append(f"{indent}return ({returned},)")
    return lines


def _trig_lines(printer_kind, angles):
    mod = "math" if printer_kind == "scalar" else "numpy"
    lines = []
    for angle, (c, s) in angles:
        lines.append(f"    {c.name} = {mod}.cos({angle.name})")
        lines.append(f"    {s.name} = {mod}.sin({angle.name})")
    return lines


def _function(kind, printer, name, args, trig, stages, outputs):
    signature = f"{args}, params" if args else "params"
    lines = [f"def {name}_{kind}({signature}):", f"    {_PARAMS}, = params"]
    lines += _trig_lines(kind, trig)
    # cse over one stage at a time keeps each pass small; a stage only uses earlier stages' symbols.
    body = []
    for stage in stages:
        body += _emit(printer, stage, [])[:-1]
    return lines + body + _emit(printer, [], outputs)


def _needed(stages, outputs):
    """The stage assignments (in order) that ``outputs`` depend on, directly or through other assignments."""
    needed = set().union(*(sp.sympify(e).free_symbols for e in outputs))
    kept = []
    for symbol, expr in reversed([a for stage in stages for a in stage]):
        if symbol in needed:
            kept.append((symbol, expr))
            needed |= expr.free_symbols
    return kept[::-1]


def _pruned(trig, stages, outputs):
    """The pruned kernel's lines: ``(trig, lines, returned, scalars)``.

    ``trig`` the (symbol, ``"cos"`` or ``"sin"``, angle) it reads, ``lines`` the (symbol, expression) in the
    order written, ``returned`` the outputs in the common subexpressions, ``scalars`` the parameters and the
    subexpressions of parameters only. One ``sympy.cse`` over the stage assignments the outputs need and the
    outputs; a common subexpression may use a stage symbol, so each line is written after the lines it reads
    (the assignments keep their order, a subexpression comes just before its first use).
    """
    kept = _needed(stages, outputs)
    symbols = [s for s, _ in kept]
    counter = iter(sp.numbered_symbols("_c"))
    replacements, reduced = sp.cse([e for _, e in kept] + list(outputs), symbols=counter, optimizations=None,
                                   order="none")
    definitions = dict(replacements)
    definitions.update(zip(symbols, reduced[: len(symbols)], strict=True))
    scalars = set(PARAMETERS.values())
    for symbol, expr in replacements:  # cse's order: a replacement uses earlier ones only
        if expr.free_symbols <= scalars:
            scalars.add(symbol)
    returned = [sp.sympify(e) for e in reduced[len(symbols):]]
    used = set().union(*(sp.sympify(e).free_symbols for e in [*definitions.values(), *returned]))
    trig_used = [(t, f, angle) for angle, (c, s) in trig for t, f in ((c, "cos"), (s, "sin")) if t in used]
    lines = []
    written = set()

    def write(symbol):
        if symbol in written or symbol not in definitions:
            return
        written.add(symbol)
        expr = definitions[symbol]
        for dep in sorted(expr.free_symbols, key=lambda s: s.name):
            write(dep)
        lines.append((symbol, expr))

    for symbol in symbols:
        write(symbol)
    for expr in returned:
        for dep in sorted(expr.free_symbols, key=lambda s: s.name):
            write(dep)
    return trig_used, lines, returned, scalars


def _pruned_function(name, args, trig, stages, outputs):
    """Batch function ``name_batch`` of only the stage assignments ``outputs`` need, cse over all of them
    (:func:`_pruned`)."""
    trig_used, body, returned, scalars = _pruned(trig, stages, outputs)
    printer = _ArrayPrinter(scalars)
    lines = [f"def {name}_batch({args}, params):", f"    {_PARAMS}, = params"]
    lines += [f"    {t.name} = numpy.{f}({angle.name})" for t, f, angle in trig_used]
    lines += [f"    {symbol.name} = {printer.doprint(expr)}" for symbol, expr in body]
    lines.append(f"    return ({', '.join(printer.doprint(e) for e in returned)},)")
    return lines


def _c_kernel(name, args, trig, stages, outputs):
    """C99 source of kernel ``name`` (:func:`_pruned`: the numpy batch function's lines and grouping), two
    functions: ``name`` with the parameters as ``params[j]`` (the subexpressions of parameters only computed once,
    before the loop) and ``name_p`` with one set per element, ``params[j * n + i]``. Both read the inputs ``args``
    as arrays of length ``n`` and write output k of element i to ``out[k * n + i]``."""
    trig_used, body, returned, scalars = _pruned(trig, stages, outputs)
    printer = _CPrinter(scalars)
    signature = ", ".join(["long n", *(f"const double *restrict {a.name}_" for a in args),
                           "const double *restrict params", "double *restrict out"])
    params = list(PARAMETERS.values())

    def element(indent, hoisted):
        lines = [f"{indent}const double {a.name} = {a.name}_[i];" for a in args]
        lines += [f"{indent}const double {t.name} = {f}({angle.name});" for t, f, angle in trig_used]
        lines += [f"{indent}const double {symbol.name} = {printer.doprint(expr)};" for symbol, expr in body
                  if not (hoisted and symbol in scalars)]
        lines += [f"{indent}out[{k}L * n + i] = {printer.doprint(e)};" for k, e in enumerate(returned)]
        return lines

    text = [f"void {name}({signature})", "{"]
    text += [f"    const double {p.name} = params[{j}];" for j, p in enumerate(params)]
    text += [f"    const double {symbol.name} = {printer.doprint(expr)};" for symbol, expr in body if symbol in scalars]
    text += ["    for (long i = 0; i < n; ++i) {", *element("        ", True), "    }", "}", ""]
    text += [f"void {name}_p({signature})", "{", "    for (long i = 0; i < n; ++i) {"]
    text += [f"        const double {p.name} = params[{j}L * n + i];" for j, p in enumerate(params)]
    text += [*element("        ", False), "    }", "}", ""]
    return text, len(returned)


def symbolic_texts(d: Derivation) -> tuple[dict, dict]:
    """Plain-text and LaTeX renderings of the model, stored with the generated code (no sympy on load).

    Parameters
    ----------
    d : Derivation
        The symbolic derivation (:func:`~inpipe_design.dynamics.derivation.derive`).

    Returns
    -------
    text : dict
        Name (e.g. ``"lagrangian_L"``, ``"A2"``) -> sympy string; matrices as nested lists.
    latex : dict
        The same names -> LaTeX.
    """
    wheel = d.stages[2].assignments
    items = {
        "coordinates": sp.Matrix(COORDINATES),
        "wall_contact_g1": d.wall_residuals[0],
        "wheel_angle_theta1": sp.Symbol("theta1"),
        "kinetic_energy_T": d.kinetic,
        "potential_energy_V": d.potential,
        "lagrangian_L": d.lagrangian,
        "generalized_forces_Q": d.generalized_forces,
        "mass_matrix_M": d.mass_matrix,
        "forcing_F": d.forcing,
        "arm_slope_beta1_phi": d.stages[0].assignments[0][1],
        "wheel_jacobian_J1_phi": wheel[0][1],
        "slip_jacobian_Jc1_psi": d.stages[-1].assignments[1][1],
        "beta_0": d.beta0_expr,
        "s_e": d.spring_length_eq_expr,
        "stiffness_matrix_d2V_dq2": d.stiffness_matrix,
        "mass_matrix_M0": d.mass_matrix_0,
        "slip_jacobian_Jc0": d.slip_jacobian_0,
        "A2": d.A2,
        "B2": d.B2,
        "C2": d.C2,
    }
    from inpipe_design.dynamics.kinematics import contact_axial_position

    items["wheel_angle_theta1"] = (COORDINATES[0] + contact_axial_position(0)) / PARAMETERS["wheel_radius"]

    def render(value, printer):
        if isinstance(value, sp.MatrixBase):
            return [[printer(entry) for entry in row] for row in value.tolist()]
        return printer(value)

    text = {k: render(v, sp.sstr) for k, v in items.items()}
    latex = {k: render(v, sp.latex) for k, v in items.items()}
    return text, latex


def generate_source(d: Derivation, key: str) -> str:
    """Python source of the numeric model for derivation ``d`` (cache key ``key`` in the header).

    Parameters
    ----------
    d : Derivation
        The symbolic derivation.
    key : str
        Cache key written into the header and ``KEY``.

    Returns
    -------
    str
        Source of a module with ``wall``, ``dynamics`` and ``linear`` functions in scalar (``math``) and batch
        (``numpy``) variants, the closed loop's ``motion_batch`` and ``motion_slip_batch``, plus the symbolic
        texts.
    """
    printers = _printers()
    tilt_trig = [(q, TRIG[q]) for q in COORDINATES[1:]]
    out = [
        f'"""Generated by inpipe_design.dynamics.codegen from the symbolic model; cache key {key}. Do not edit."""',
        "import math  # noqa: F401",
        "import numpy  # noqa: F401",
        "",
        f"KEY = {key!r}",
        f"N_WHEELS = {N_WHEELS}",
        "",
    ]
    text, latex = symbolic_texts(d)
    out += [f"SYMBOLIC_TEXT = {text!r}", f"SYMBOLIC_LATEX = {latex!r}", ""]
    wall_outputs = [*d.wall_residuals, *d.wall_residual_slopes]
    dyn_args = ", ".join(s.name for s in (*COORDINATES, *RATES, *ARM_ANGLES, *TORQUES, AXIAL_FORCE))
    m = d.mass_matrix
    dyn_outputs = [m[0, 0], m[0, 1], m[0, 2], m[1, 1], m[1, 2], m[2, 2], *d.forcing,
                   *[d.wheel_jacobian[i, k] for i in range(N_WHEELS) for k in range(3)], *d.wheel_convective,
                   *[d.slip_jacobian[i, k] for i in range(N_WHEELS) for k in range(3)]]
    lin_stages = [[(d.beta0, d.beta0_expr)], [(d.spring_length_eq, d.spring_length_eq_expr)]]
    lin_outputs = [*d.A, *d.B, *d.stiffness_matrix, *d.mass_matrix_0, *d.damping_matrix_0, *d.residual_0,
                   d.beta0, d.spring_length_eq, *d.slip_jacobian_0]
    # The closed loop's right-hand side (module docstring): the wheel torques enter as J^T tau outside.
    no_torque = {tau: 0 for tau in TORQUES}
    motion_outputs = [*dyn_outputs[:6], *[f.xreplace(no_torque) for f in d.forcing],
                      *[d.wheel_jacobian[i, k] for i in range(N_WHEELS) for k in range(3)],
                      *[sp.Symbol(f"{b.name}_{q.name}") for b in ARM_ANGLES for q in COORDINATES[1:]]]
    slip_outputs = [d.slip_jacobian[i, k] for i in range(N_WHEELS) for k in range(3)]
    motion_args = ", ".join(s.name for s in (*COORDINATES, *RATES, *ARM_ANGLES, AXIAL_FORCE))
    for kind, printer in printers.items():
        wall_trig = tilt_trig + [(b, ARM_TRIG[b]) for b in ARM_ANGLES]
        out += _function(kind, printer, "wall", ", ".join(s.name for s in (COORDINATES[1], COORDINATES[2],
                                                                             *ARM_ANGLES)),
                         wall_trig, [], wall_outputs)
        out.append("")
        stages = [stage.assignments for stage in d.stages]
        out += _function(kind, printer, "dynamics", dyn_args, wall_trig, stages, dyn_outputs)
        out.append("")
        out += _function(kind, printer, "linear", "", [], lin_stages, lin_outputs)
        out.append("")
        if kind == "batch":
            out += _pruned_function("motion", motion_args, wall_trig, stages, motion_outputs)
            out.append("")
            out += _pruned_function("motion_slip", motion_args, wall_trig, stages, motion_outputs + slip_outputs)
            out.append("")
    # The compiled kernels (inpipe_design.dynamics.compiled): the same lines as wall_batch, motion_batch and
    # motion_slip_batch in C; compiled on first use, not here (no compiler needed to derive the model).
    c_text = [f"/* Generated by inpipe_design.dynamics.codegen; cache key {key}. Do not edit. */", "#include <math.h>",
              ""]
    kernels = {}
    wall_args = (COORDINATES[1], COORDINATES[2], *ARM_ANGLES)
    motion_symbols = (*COORDINATES, *RATES, *ARM_ANGLES, AXIAL_FORCE)
    for name, args, kernel_stages, outputs in (
            ("wall", wall_args, [], wall_outputs),
            ("motion", motion_symbols, stages, motion_outputs),
            ("motion_slip", motion_symbols, stages, motion_outputs + slip_outputs)):
        lines, count = _c_kernel(name, args, wall_trig, kernel_stages, outputs)
        c_text += lines
        kernels[name] = (len(args), count)
    out += [f"C_SOURCE = {chr(10).join(c_text)!r}", f"C_KERNELS = {kernels!r}", f"N_PARAMS = {len(PARAMETERS)}", ""]
    return "\n".join(out) + "\n"
