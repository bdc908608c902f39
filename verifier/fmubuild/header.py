"""Generate ``model_variables.h``: the C side of a :class:`~verifier.fmubuild.spec.ModelSpec`.

It holds the value-reference macros, the ``ModelVariables`` struct (one member per FMI variable;
scalar variables with a ``c_field`` such as ``M[0][2]`` are gathered into C arrays), the
``ModelInternal`` struct (model memory that belongs to the FMU state), the start values and the
table the glue uses to map a value reference to its type, causality and struct offset. The
tables are compiled only into the glue (``FMU_GLUE_IMPLEMENTATION``).
"""

from __future__ import annotations

import re

from .model_description import fmt_value
from .spec import ModelSpec

_SUBSCRIPT = re.compile(r"\[(\d+)\]")
_C_ENUM = {"Real": "VT_REAL", "Integer": "VT_INTEGER", "Boolean": "VT_BOOLEAN",
           "parameter": "CA_PARAMETER", "input": "CA_INPUT", "output": "CA_OUTPUT",
           "local": "CA_LOCAL", "fixed": "VA_FIXED", "tunable": "VA_TUNABLE",
           "discrete": "VA_DISCRETE", "continuous": "VA_CONTINUOUS"}
_INTERNAL_TYPES = {"double", "int", "int32_t", "int64_t", "uint64_t"}


def _c_string(text: str) -> str:
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"') + '"'


def _c_comment(text: str) -> str:
    return text.replace("*/", "* /")


def _struct_members(spec: ModelSpec) -> list[tuple[str, str, list[int], str]]:
    """(c_type, base name, dims, comment) per struct member, in first-appearance order."""
    members: dict[str, list] = {}
    for v in spec.variables:
        base = v.field.split("[", 1)[0]
        subs = [int(s) for s in _SUBSCRIPT.findall(v.field)]
        if base not in members:
            comment = v.description if not subs else f"{v.name}..: {v.description}"
            unit = f" [{v.unit}]" if v.unit else ""
            members[base] = [v.c_type, base, [0] * len(subs), _c_comment(comment + unit)]
        entry = members[base]
        if entry[0] != v.c_type or len(entry[2]) != len(subs):
            raise ValueError(f"{spec.model_identifier}: inconsistent C array {base}")
        entry[2] = [max(d, s + 1) for d, s in zip(entry[2], subs)]
    return [tuple(m) for m in members.values()]


def _c_literal(v) -> str:
    if v.type == "Real":
        return fmt_value(float(v.start))
    if v.type == "Boolean":
        return "fmi2True" if v.start else "fmi2False"
    return str(int(v.start))


def _bounds(v) -> str:
    """``flags, min, max`` of a VarInfo: the spec's bounds as exact C99 hex-float literals."""
    flags = []
    if v.min is not None:
        flags.append("HAS_MIN" + (" | MIN_EXCLUSIVE" if v.min_exclusive else ""))
    if v.max is not None:
        flags.append("HAS_MAX" + (" | MAX_EXCLUSIVE" if v.max_exclusive else ""))
    lo = float(v.min).hex() if v.min is not None else "0.0"
    hi = float(v.max).hex() if v.max is not None else "0.0"
    return f"{' | '.join(flags) or '0'}, {lo}, {hi}"


def header_text(spec: ModelSpec, guid: str) -> str:
    """The C header (model_variables.h) of ``spec``: value references, start values and the
    GUID ``guid``, shared with modelDescription.xml."""
    spec.check()
    ident = spec.model_identifier
    out = [f"/* Generated from the Python spec of {ident} by verifier.fmubuild.header. Do not edit:",
           " * names, value references and start values are shared with modelDescription.xml. */",
           "#ifndef MODEL_VARIABLES_H", "#define MODEL_VARIABLES_H", "",
           "#include <stddef.h>", "#include <stdint.h>", '#include "fmi2TypesPlatform.h"', "",
           f"#define MODEL_IDENTIFIER_STRING {_c_string(ident)}",
           f"#define MODEL_GUID {_c_string(guid)}",
           f"#define MODEL_N_VARIABLES {len(spec.variables)}",
           f"#define MODEL_N_LOG_CATEGORIES {len(spec.log_categories)}", "",
           "/* value references */"]
    for v in spec.variables:
        out.append(f"#define VR_{v.name} {spec.value_reference(v.name)}")
    out += ["", "typedef struct {"]
    for c_type, base, dims, comment in _struct_members(spec):
        dim = "".join(f"[{d}]" for d in dims)
        out.append(f"    {c_type} {base}{dim};  /* {comment} */")
    out += ["} ModelVariables;", "", "typedef struct {"]
    if not spec.internal:
        out.append("    int unused;")
    for f in spec.internal:
        if f.c_type not in _INTERNAL_TYPES:
            raise ValueError(f"{ident}: internal field {f.name}: type {f.c_type}")
        dim = f"[{f.count}]" if f.count > 1 else ""
        out.append(f"    {f.c_type} {f.name}{dim};  /* {_c_comment(f.description)} */")
    out += ["} ModelInternal;", "",
            "#ifdef FMU_GLUE_IMPLEMENTATION",
            "static const VarInfo MODEL_VARIABLE_INFO[MODEL_N_VARIABLES] = {"]
    for v in spec.variables:
        out.append(f"    {{{_c_string(v.name)}, {_C_ENUM[v.type]}, {_C_ENUM[v.causality]}, "
                   f"{_C_ENUM[v.variability]}, offsetof(ModelVariables, {v.field}), "
                   f"{_bounds(v)}}},")
    out += ["};", "",
            "static const char *const MODEL_LOG_CATEGORIES[MODEL_N_LOG_CATEGORIES] = {"]
    out += [f"    {_c_string(name)}," for name, _ in spec.log_categories]
    out += ["};", "", "static void model_set_start_values(ModelVariables *v)", "{"]
    for v in spec.variables:
        if v.start is not None:
            out.append(f"    v->{v.field} = {_c_literal(v)};")
    out += ["}", "#endif /* FMU_GLUE_IMPLEMENTATION */", "", "#endif /* MODEL_VARIABLES_H */", ""]
    return "\n".join(out)
