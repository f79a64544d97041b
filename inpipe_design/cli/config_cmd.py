"""``inpipe config show|validate|schema|init``."""

from __future__ import annotations

import datetime as _dt
import json
import os
import tempfile
from pathlib import Path
from typing import Annotated

import typer

from inpipe_design.cli.common import (
    BUNDLED_DESIGN,
    ConfigArg,
    DebugOpt,
    JsonOpt,
    SetOpt,
    design_file_line,
    guarded,
    load,
)
from inpipe_design.config import DesignConfig, config_hash, config_to_si_dict, default_config_path, load_config
from inpipe_design.config.loader import UNITS_KEY
from inpipe_design.errors import ConfigError
from inpipe_design.version import __version__

app = typer.Typer(help="Show, validate, describe and copy design files.", no_args_is_help=True)


@app.command("show")
def show(config: ConfigArg = None, set_: SetOpt = None, as_json: JsonOpt = False, debug: DebugOpt = False) -> None:
    """Print the resolved design (after --set overrides) in SI units: a valid design file (``units: SI``).

    The text is YAML with bare SI numbers under the same key paths as --json; each leaf's unit and source is in its
    comment. `inpipe config show > mine.yaml` gives a design file that loads to the same config hash.
    """
    with guarded(debug):
        from inpipe_design.config.resolved import resolved_si_yaml  # not needed by `config validate` (cli/main.py)
        from inpipe_design.report.output import dumps_json

        cfg = load(config, set_)
        data = config_to_si_dict(cfg)
        if as_json:
            print(dumps_json({"config": data, "sources": cfg.sources, "origin": cfg.origin,
                              "config_hash": config_hash(cfg)}))
        else:
            print(f"# {design_file_line(cfg)}")
            print(resolved_si_yaml(cfg).rstrip())


@app.command("validate")
def validate(config: ConfigArg = None, set_: SetOpt = None, debug: DebugOpt = False) -> None:
    """Check a design file; exit 0 when valid, 2 with a one-line reason per problem when not."""
    with guarded(debug):
        cfg = load_config(config, set_ or [])
        print(design_file_line(cfg))
        print(f"{cfg.origin}: valid ({cfg.name})")


def _init_header(source: Path) -> str:
    created = _dt.datetime.now(_dt.UTC).replace(microsecond=0).isoformat().replace("+00:00", "Z")
    return (
        f"# Copied from {BUNDLED_DESIGN} (inpipe-design {__version__}, {source}) by `inpipe config init`\n"
        f"# on {created}. Every value below still describes the paper's robot, and its `source` note says where\n"
        f"# that value came from (the paper, a datasheet, or `assumed: ...`): when you change a value, update its\n"
        f"# `source` too. Give the design its own `name:` so that its reports do not go to reports/paper-robot/.\n"
        f"# Run it with `inpipe design <this file>`; `inpipe config validate <this file>` checks it.\n"
        f"#\n"
    )


@app.command("init")
def init(
    path: Annotated[Path, typer.Argument(help="Where to write the copy.", show_default=True)] = Path("design.yaml"),
    force: Annotated[bool, typer.Option("--force", help="Overwrite PATH if it exists.")] = False,
    debug: DebugOpt = False,
) -> None:
    """Write an editable copy of the bundled paper design (comments kept) to PATH (default design.yaml).

    An existing file is kept unless --force is given (exit 2).
    """
    with guarded(debug):
        from inpipe_design.config.files import check_name_lengths, check_output_file

        source = default_config_path()
        check_name_lengths(path, "")
        try:
            if path.is_dir():
                raise ConfigError(f"{path}: is a folder; give the design file's name, e.g. {path / 'design.yaml'}")
            # lexists: a link to nothing counts as there (writing through it would make a file elsewhere)
            if os.path.lexists(path) and not force:
                raise ConfigError(f"{path}: exists; not overwritten (give --force to replace it, or another PATH)")
        except OSError as exc:  # a name too long for the file system, say
            raise ConfigError(f"{str(path)[:80]}: cannot use this path ({exc.strerror or exc})") from None
        check_output_file(path, "PATH")
        text = source.read_text(encoding="utf-8")
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
            # a new file renamed over the old one: --force replaces a link itself, never writes through it
            handle, temp = tempfile.mkstemp(prefix=f".{path.name[:40]}.", dir=path.parent)
            try:
                with os.fdopen(handle, "w", encoding="utf-8") as stream:
                    stream.write(_init_header(source) + text)
                os.chmod(temp, 0o666 & ~_umask())
                os.replace(temp, path)
            except BaseException:
                Path(temp).unlink(missing_ok=True)
                raise
        except OSError as exc:
            raise ConfigError(f"{path}: cannot write the design file ({exc.strerror or exc})") from None
        print(design_file_line(source))
        print(f"wrote {path}: an editable copy of {BUNDLED_DESIGN}; run `inpipe design {path}`")


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def _has_provenance_branch(node) -> bool:
    if isinstance(node, dict):
        if node.get("type") == "object" and set(node.get("properties", {})) == {"value", "source"}:
            return True
        return any(_has_provenance_branch(v) for v in node.values())
    if isinstance(node, list):
        return any(_has_provenance_branch(v) for v in node)
    return False


def _is_section(node) -> bool:
    return "$ref" in json.dumps(node)


def _allow_provenance(document: dict) -> dict:
    """Let every leaf (not only quantities) be written as ``{value, source}``, as the loader accepts."""
    for model in document.get("$defs", {}).values():
        for name, prop in model.get("properties", {}).items():
            if _is_section(prop) or _has_provenance_branch(prop):
                continue
            core = {k: v for k, v in prop.items() if k not in ("title", "description", "default")}
            wrapped = {
                "type": "object",
                "properties": {"value": core, "source": {"type": "string"}},
                "required": ["value"],
                "additionalProperties": False,
            }
            meta = {k: v for k, v in prop.items() if k in ("title", "description", "default")}
            model["properties"][name] = {"anyOf": [core, wrapped], **meta}
    return document


@app.command("schema")
def schema() -> None:
    """Print the JSON Schema of design files (for editors)."""
    with guarded():
        document = _allow_provenance(DesignConfig.model_json_schema())
        document.setdefault("properties", {})[UNITS_KEY] = {
            "enum": ["SI"], "description": "bare numbers are SI values (what `inpipe config show` prints); leave "
            "it out to give every physical value its unit"}
        document["$schema"] = "https://json-schema.org/draft/2020-12/schema"
        document["title"] = "inpipe-design design file"
        print(json.dumps(document, indent=2))
