"""PLCopen XML export: any compiled plclab project as a TC6 v2.01 `plc.xml`."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from collections.abc import Mapping

from plc_runtime.lang import ast, il, ladder, st_text
from plc_runtime.lang.plcopen.layout import Signatures, layout
from plc_runtime.lang.plcopen.tree import NS, POU_KINDS, SECTIONS, XHTML, sub
from plc_runtime.lang.types import ELEMENTARY

_SECTION_TAGS = {kind: tag for tag, kind in SECTIONS.items()}
_POU_TYPES = {kind: name for name, kind in POU_KINDS.items()}


def export(units: list[ast.Unit], library: Mapping[str, type], name: str = "plclab") -> str:
    """A PLCopen XML project of the units' types, POUs and configurations.

    Ladder POUs get an LD body laid out on a grid (every instruction has a drawing); IL POUs their
    IL as written; ST and imported POUs get their statements as an ST body.
    """
    ladders = [lp for u in units if isinstance(u, ladder.LadderUnit) for lp in u.ladders]
    sigs = _signatures(units, library)
    ET.register_namespace("", NS)
    ET.register_namespace("xhtml", XHTML)
    project = ET.Element(f"{{{NS}}}project")
    sub(
        project,
        "fileHeader",
        companyName="plclab",
        productName="plclab",
        productVersion="1",
        creationDateTime="1970-01-01T00:00:00",
    )
    header = sub(project, "contentHeader", name=name)
    coords = sub(header, "coordinateInfo")
    for lang in ("fbd", "ld", "sfc"):
        sub(sub(coords, lang), "scaling", x="10", y="10")
    types = sub(project, "types")
    data_types = sub(types, "dataTypes")
    for unit in units:
        for td in unit.types:
            dt = sub(data_types, "dataType", name=td.name)
            _type(sub(dt, "baseType"), td.type)
            if td.init is not None:
                _value(sub(dt, "initialValue"), td.init)
    pous = sub(types, "pous")
    for unit in units:
        for pou in unit.pous:
            rungs = next((lp.rungs for lp in ladders if lp.pou is pou), None)
            _pou(sub(pous, "pou", name=pou.name, pouType=_POU_TYPES[pou.kind]), pou, rungs, sigs)
    configurations = sub(sub(project, "instances"), "configurations")
    for unit in units:
        for conf in unit.configurations:
            _configuration(sub(configurations, "configuration", name=conf.name), conf)
    ET.indent(project)
    return "<?xml version='1.0' encoding='utf-8'?>\n" + ET.tostring(project, encoding="unicode") + "\n"


def _signatures(units: list[ast.Unit], library: Mapping[str, type]) -> Signatures:
    pous = [pou for unit in units for pou in unit.pous]

    def params(pou: ast.Pou, *kinds: str) -> tuple[tuple[str, str], ...]:
        return tuple((d.name, "") for s in pou.sections if s.kind in kinds for d in s.decls)

    functions = {
        pou.name: ladder.Signature(params(pou, "VAR_INPUT", "VAR_IN_OUT"), params(pou, "VAR_OUTPUT"))
        for pou in pous
        if pou.kind == "FUNCTION"
    }
    return Signatures(ladder.signatures(units, library), functions, frozenset(pou.name for pou in pous))


def _type(holder: ET.Element, spec: ast.TypeSpec) -> None:
    if isinstance(spec, ast.NamedType):
        if spec.name in ELEMENTARY:
            sub(holder, spec.name)
        else:
            sub(holder, "derived", name=spec.name)
    elif isinstance(spec, ast.StringType):
        attrs = {"length": st_text.expr(spec.length)} if spec.length is not None else {}
        sub(holder, "wstring" if spec.name == "WSTRING" else "string", **attrs)
    elif isinstance(spec, ast.ArrayType):
        array = sub(holder, "array")
        for low, high in spec.ranges:
            sub(array, "dimension", lower=st_text.expr(low), upper=st_text.expr(high))
        _type(sub(array, "baseType"), spec.element)
    elif isinstance(spec, ast.EnumType):
        values = sub(sub(holder, "enum"), "values")
        for value, _ in spec.values:
            sub(values, "value", name=value)
    elif isinstance(spec, ast.StructType):
        struct = sub(holder, "struct")
        for decl in spec.fields:
            _variable(struct, decl)
    else:
        subrange = sub(holder, "subrangeSigned")
        sub(subrange, "range", lower=st_text.expr(spec.low), upper=st_text.expr(spec.high))
        _type(sub(subrange, "baseType"), spec.base)


def _value(holder: ET.Element, init: ast.Initializer) -> None:
    if isinstance(init, ast.ArrayInit):
        array = sub(holder, "arrayValue")
        for count, item in init.items:
            value = sub(array, "value", repeatCount=str(count))
            if item is not None:  # `3()`, the element type's default, is a value left empty
                _value(value, item)
    elif isinstance(init, ast.StructInit):
        struct = sub(holder, "structValue")
        for member, item, _ in init.fields:
            _value(sub(struct, "value", member=member), item)
    else:
        sub(holder, "simpleValue", value=st_text.expr(init))


def _variable(parent: ET.Element, decl: ast.VarDecl) -> None:
    attrs = {"name": decl.spelling, **({"address": decl.location} if decl.location else {})}
    var = sub(parent, "variable", **attrs)
    _type(sub(var, "type"), decl.type)
    if decl.init is not None:
        _value(sub(var, "initialValue"), decl.init)


def _sections(parent: ET.Element, sections: list[ast.VarSection]) -> None:
    for section in sections:
        attrs = {k: "true" for k, on in (("retain", section.retain), ("constant", section.constant)) if on}
        holder = sub(parent, _SECTION_TAGS[section.kind], **attrs)
        for decl in section.decls:
            _variable(holder, decl)


def _pou(node: ET.Element, pou: ast.Pou, rungs: list[ladder.Rung] | None, sigs: Signatures) -> None:
    """The interface, then the body: LD for ladder (its pins' temporaries instead of the ST's), else ST."""
    interface = sub(node, "interface")
    if pou.return_type is not None:
        _type(sub(interface, "returnType"), pou.return_type)
    body = sub(node, "body")
    if rungs is not None:
        drawn = layout(rungs, sigs)
        sections = [
            s for s in pou.sections if not (s.decls and s.decls[0].name.startswith(ladder.TEMP_PREFIX))
        ]
        if drawn.temps:
            decls = [
                ast.VarDecl(t, ast.NamedType("BOOL", pou.span), None, None, pou.span) for t in drawn.temps
            ]
            sections.append(ast.VarSection("VAR_TEMP", False, False, decls, pou.span))
        _sections(interface, sections)
        body.append(drawn.ld)
    elif isinstance(pou, il.IlPou):
        _sections(interface, il.user_sections(pou))
        ET.SubElement(sub(body, "IL"), f"{{{XHTML}}}p").text = pou.il
    else:
        _sections(interface, pou.sections)
        text = "\n".join(st_text.statements(pou.body))
        ET.SubElement(sub(body, "ST"), f"{{{XHTML}}}p").text = text


def _configuration(node: ET.Element, conf: ast.Configuration) -> None:
    for res in conf.resources:
        resource = sub(node, "resource", name=res.name or "RES0")
        for task in res.tasks:
            attrs = {"name": task.name, "priority": st_text.expr(task.priority) if task.priority else "0"}
            if task.interval is not None:
                attrs["interval"] = st_text.expr(task.interval)
            holder = sub(resource, "task", **attrs)
            for inst in res.programs:
                if inst.task == task.name:
                    sub(holder, "pouInstance", name=inst.name, typeName=inst.type_name)
        _sections(resource, res.globals)
        for inst in res.programs:
            if inst.task is None:
                sub(resource, "pouInstance", name=inst.name, typeName=inst.type_name)
    _sections(node, conf.globals)
