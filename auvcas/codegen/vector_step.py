"""``cl_step4``: the closed-loop step of four runs at once, as C over GCC vector types.

CasADi generates scalar C.  For the Monte Carlo batch (``auvcas/c/auvcas_batch.c``) the
same step is emitted here from the Function's instruction list, each work register a
vector of :data:`LANES` doubles (one lane per run): the arithmetic becomes SIMD
instructions, sin/cos and tanh are vector functions of ``auvcas/c/auvcas_vmath.h``, and the
other libm calls (atan, ...) run lane by lane.  The lanes are
independent evaluations of the very instructions of ``cl_step``, in the same order, so
each lane equals ``cl_step`` on its own inputs up to floating-point contraction (FMA),
i.e. round-off.  A compiler without GCC vector extensions (``__GNUC__`` undefined), or a
graph with an instruction not listed here, gets ``cl_step4`` as four ``cl_step`` calls.

``cl_step4(in, out)``: ``in[i * LANES + l]`` is input ``i`` of lane ``l`` (shared inputs
simply point at the same array), ``out[j * LANES + l]`` output ``j`` of lane ``l``.
"""

from __future__ import annotations

import math

import casadi as ca

__all__ = [
    "ATAN_CHOICES",
    "ATAN_ENV",
    "LANES",
    "LIBMVEC_MARKER",
    "VECTOR_FILE",
    "VMATH_FILE",
    "vector_step_source",
]

#: Runs per vector step (4 doubles: one AVX2 register).
LANES = 4  # as auvcas_vmath.h and AUVCAS_LANES of auvcas_batch.c

#: Name of the generated C file.
VECTOR_FILE = "auvcas_vstep.c"

#: The hand-written header it includes (package data ``auvcas/c``): the vector types, the
#: mask macros and the vector sin/cos and tanh, written for 4 lanes.
VMATH_FILE = "auvcas_vmath.h"

#: How ``cl_step4`` computes atan: ``"libm"`` lane by lane (bit-equal to ``cl_step``, the
#: default) or ``"libmvec"``, glibc's 4-lane AVX2 ``_ZGVdN4v_atan`` where the build finds it
#: (<= 2 ulp from libm's atan measured, so results change in the last bits; libm otherwise).
ATAN_CHOICES = ("libm", "libmvec")

#: Environment variable read by :func:`auvcas.codegen.mission_lib.closed_loop_sources` for
#: the default of its ``vector_atan`` (one of :data:`ATAN_CHOICES`; unset: ``"libm"``).
ATAN_ENV = "AUVCAS_VECTOR_ATAN"

#: Line of a generated file that asks :func:`auvcas.codegen.compiler.build_library` to
#: link libmvec (after its probe) and define ``AUVCAS_HAVE_LIBMVEC``.
LIBMVEC_MARKER = "#define AUVCAS_WANT_LIBMVEC 1"

_OPS: dict[int, str] = {}


def _op(name: str, template: str) -> None:
    code = getattr(ca, name, None)
    if code is not None:
        _OPS[code] = template


# whole-vector expressions ({a}, {b}: the argument registers)
for _name, _tpl in (
    ("OP_ADD", "V {a} + {b}"), ("OP_SUB", "V {a} - {b}"), ("OP_MUL", "V {a} * {b}"),
    ("OP_DIV", "V {a} / {b}"), ("OP_NEG", "V -{a}"), ("OP_TWICE", "V {a} + {a}"),
    ("OP_SQ", "V {a} * {a}"), ("OP_INV", "V 1.0 / {a}"), ("OP_ASSIGN", "V {a}"),
):  # fmt: skip
    _op(_name, _tpl)
# vector masks (comparisons give -1/0 integer lanes): 1.0/0.0, selections, |x|, fmin/fmax
# with C99's NaN rule (a NaN argument loses to a number), all without leaving the registers;
# "P": a helper of auvcas_vmath.h taking pointers (sin/cos are paired, see _body)
for _name, _tpl in (
    ("OP_FABS", "V AUVCAS_V4_ABS({a})"), ("OP_TANH", "P auvcas_v4_tanh"),
    ("OP_LT", "V AUVCAS_TRUTH({a} < {b})"), ("OP_LE", "V AUVCAS_TRUTH({a} <= {b})"),
    ("OP_EQ", "V AUVCAS_TRUTH({a} == {b})"), ("OP_NE", "V AUVCAS_TRUTH({a} != {b})"),
    ("OP_NOT", "V AUVCAS_TRUTH({a} == 0.0)"),
    ("OP_AND", "V AUVCAS_TRUTH(({a} != 0.0) & ({b} != 0.0))"),
    ("OP_OR", "V AUVCAS_TRUTH(({a} != 0.0) | ({b} != 0.0))"),
    ("OP_IF_ELSE_ZERO", "V (auvcas_v4)((auvcas_v4i){b} & ({a} != 0.0))"),
    ("OP_FMAX", "V AUVCAS_SELECT(({a} > {b}) | ({b} != {b}), {a}, {b})"),
    ("OP_FMIN", "V AUVCAS_SELECT(({a} < {b}) | ({b} != {b}), {a}, {b})"),
):  # fmt: skip
    _op(_name, _tpl)
# lane by lane ({a}, {b}: the argument lanes): the libm calls
for _name, _tpl in (
    ("OP_SQRT", "L sqrt({a})"),
    ("OP_TAN", "L tan({a})"), ("OP_ATAN", "L atan({a})"),
    ("OP_EXP", "L exp({a})"), ("OP_LOG", "L log({a})"), ("OP_POW", "L pow({a}, {b})"),
    ("OP_CONSTPOW", "L pow({a}, {b})"),
):  # fmt: skip
    _op(_name, _tpl)


def _const(x: float) -> str:
    if math.isnan(x):
        return "NAN"
    if math.isinf(x):
        return "INFINITY" if x > 0 else "-INFINITY"
    return repr(float(x))


def _trig_partners(f: ca.Function) -> dict[int, int]:
    """``{k: j}``: instruction ``k`` (SIN or COS) and a later ``j`` (the other one) of the same
    register, before that register is written again.

    Computing the pair in one lane loop lets the compiler call ``sincos`` once instead of
    ``sin`` and ``cos`` (as it does in CasADi's scalar code).
    """
    other = {ca.OP_SIN: ca.OP_COS, ca.OP_COS: ca.OP_SIN}
    pairs: dict[int, int] = {}
    taken: set[int] = set()
    n = f.n_instructions()
    for k in range(n):
        op = f.instruction_id(k)
        if op not in other or k in taken:
            continue
        a = f.instruction_input(k)[0]
        for j in range(k + 1, n):
            if f.instruction_id(j) == other[op] and f.instruction_input(j)[0] == a:
                pairs[k] = j
                taken.add(j)
                break
            if f.instruction_id(j) != ca.OP_OUTPUT and f.instruction_output(j)[0] == a:
                break  # the argument is overwritten first
    return pairs


def _body(f: ca.Function, atan: str = "libm") -> list[str] | None:
    """The vector statements of ``f``, or None if it has an instruction not in the table."""
    ops = dict(_OPS)
    if atan == "libmvec":
        ops[ca.OP_ATAN] = "P auvcas_v4_atan"
    lines = []
    pairs = _trig_partners(f)
    early = {j: k for k, j in pairs.items()}  # computed with their partner
    for k in range(f.n_instructions()):
        op = f.instruction_id(k)
        o = f.instruction_output(k)
        i = f.instruction_input(k)
        if op == ca.OP_INPUT:
            lanes = ", ".join(f"in[{i[0] * LANES + ln}][{i[1]}]" for ln in range(LANES))
            lines.append(f"  w[{o[0]}] = (auvcas_v4){{{lanes}}};")
        elif op == ca.OP_OUTPUT:
            for ln in range(LANES):
                lines.append(f"  out[{o[0] * LANES + ln}][{o[1]}] = w[{i[0]}][{ln}];")
        elif op == ca.OP_CONST:
            c = _const(f.instruction_constant(k))
            lines.append(f"  w[{o[0]}] = (auvcas_v4){{{', '.join([c] * LANES)}}};")
        elif op in (ca.OP_SIN, ca.OP_COS) and k not in early:
            # sin and cos of w[a] together; a later partner's value waits in p{k}
            s_out, c_out = (f"w[{o[0]}]", f"p{k}") if op == ca.OP_SIN else (f"p{k}", f"w[{o[0]}]")
            lines.append(f"  auvcas_v4 p{k};")
            lines.append(f"  auvcas_v4_sincos(&w[{i[0]}], &{s_out}, &{c_out});")
            if k not in pairs:
                lines.append(f"  (void)p{k};")
        elif k in early:
            lines.append(f"  w[{o[0]}] = p{early[k]};")
        elif op in ops:
            kind, tpl = ops[op].split(" ", 1)
            if kind == "P":  # a helper taking pointers (no vector crosses a call boundary)
                lines.append(f"  {tpl}(&w[{i[0]}], &w[{o[0]}]);")
            elif kind == "V":
                args = {"a": f"w[{i[0]}]", "b": f"w[{i[1]}]" if len(i) > 1 else ""}
                lines.append(f"  w[{o[0]}] = {tpl.format(**args)};")
            else:
                args = {"a": f"w[{i[0]}][l]", "b": f"w[{i[1]}][l]" if len(i) > 1 else ""}
                lines.append(
                    f"  for (l = 0; l < {LANES}; ++l) w[{o[0]}][l] = {tpl.format(**args)};"
                )
        else:
            return None
    return lines


def vector_step_source(step: ca.Function, header: str, atan: str = "libm") -> str:
    """C source of ``cl_step4`` for the generated ``step`` (``cl_step``, declared in
    ``header``, with dense inputs and outputs).

    ``atan`` (one of :data:`ATAN_CHOICES`): ``"libmvec"`` asks for glibc's vector atan
    (:data:`LIBMVEC_MARKER`); a build without it falls back to libm lane by lane.
    """
    if atan not in ATAN_CHOICES:
        raise ValueError(f"atan must be one of {ATAN_CHOICES}, got {atan!r}")
    body = (
        _body(step, atan)
        if all(step.sparsity_in(i).is_dense() for i in range(step.n_in()))
        and all(step.sparsity_out(j).is_dense() for j in range(step.n_out()))
        else None
    )
    n_in, n_out = step.n_in(), step.n_out()
    fallback = [
        f"  const casadi_real *arg[{n_in}];",
        f"  casadi_real *res[{n_out}];",
        f"  casadi_int iw[{max(step.sz_iw(), 1)}];",
        f"  casadi_real wk[{max(step.sz_w(), 1)}];",
        "  int l, i;",
        f"  for (l = 0; l < {LANES}; ++l) {{",
        f"    for (i = 0; i < {n_in}; ++i) arg[i] = in[i * {LANES} + l];",
        f"    for (i = 0; i < {n_out}; ++i) res[i] = out[i * {LANES} + l];",
        "    if (cl_step(arg, res, iw, wk, 0)) return 1;",
        "  }",
        "  return 0;",
    ]
    vector = [
        f"  auvcas_v4 w[{max(step.sz_w(), 1)}];",
        "  int l;",
        *(body or []),
        "  (void)l;",
        "  return 0;",
    ]
    return "\n".join([
        "/* auvcas_vstep.c: cl_step for four runs at once (auvcas.codegen.vector_step). */",
        *([LIBMVEC_MARKER] if atan == "libmvec" else []),
        "#include <math.h>",
        '#include "auvcas_fastmath.h"',
        f'#include "{header}"',
        "",
        f"/* in[i * {LANES} + l]: input i of lane l; out[j * {LANES} + l]: output j of lane l */",
        "int cl_step4(const double *const *in, double *const *out);",
        "",
        "#if defined(__GNUC__) && " + ("1" if body is not None else "0"),
        f'#include "{VMATH_FILE}"',
        "int cl_step4(const double *const *in, double *const *out) {",
        *vector,
        "}",
        "#else",
        "/* four cl_step calls */",
        "int cl_step4(const double *const *in, double *const *out) {",
        *fallback,
        "}",
        "#endif",
        "",
    ])  # fmt: skip
