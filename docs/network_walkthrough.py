"""Regenerate the command outputs and figures of docs/network.md from real runs of ``inpipe network``.

Run: ``python docs/network_walkthrough.py`` (needs ``pip install 'inpipe-design[network]'``). Every fenced block that
follows a ``<!-- run: ARGS -->`` line of docs/network.md is replaced by the output of ``inpipe ARGS`` (stdout, then
the stderr lines); every ``<!-- figure: NAME ARGS -->`` line writes the coverage figure of ``inpipe ARGS --out``
to docs/figures/NAME.png. Absolute paths are shortened (the checkout to ``.``, WNTR's library to ``<wntr library>``).
"""

from __future__ import annotations

import os
import re
import shlex
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DOC = ROOT / "docs" / "network.md"
RUN = re.compile(r"^<!-- run: (?P<args>.+?) -->\n```text\n(?:(?!```).*\n)*```$", re.MULTILINE)
FIGURE = re.compile(r"^<!-- figure: (?P<name>\S+) (?P<args>.+?) -->$", re.MULTILINE)


def _inpipe(args: list[str], env: dict[str, str]) -> str:
    done = subprocess.run([sys.executable, "-m", "inpipe_design", *args], capture_output=True, text=True, env=env,
                          cwd=ROOT)
    text = done.stdout.rstrip("\n")
    if done.stderr.strip():
        text += "\n" + done.stderr.rstrip("\n")
    text += f"\n(exit code {done.returncode})"
    library = _library()
    if library:
        text = text.replace(library, "<wntr library>")
    return text.replace(str(ROOT) + os.sep, "./").replace(str(ROOT), ".")


def _library() -> str:
    try:
        import wntr
    except ImportError:
        return ""
    return str(Path(wntr.library.model_library.get_filepath("Net3")).parent)


def main() -> None:
    text = DOC.read_text(encoding="utf-8")
    with tempfile.TemporaryDirectory(prefix="network-doc-") as folder:
        env = {**os.environ, "INPIPE_CACHE_DIR": str(Path(folder) / "cache"), "MPLBACKEND": "Agg",
               "PYTHONPATH": str(ROOT)}

        def run(match: re.Match) -> str:
            args = shlex.split(match["args"])
            return f"<!-- run: {match['args']} -->\n```text\n{_inpipe(args[1:], env)}\n```"

        text = RUN.sub(run, text)
        for match in FIGURE.finditer(text):
            out = Path(folder) / match["name"]
            _inpipe([*shlex.split(match["args"])[1:], "--out", str(out)], env)
            shutil.copy(out / "network_coverage.png", ROOT / "docs" / "figures" / f"{match['name']}.png")
    DOC.write_text(text, encoding="utf-8")


if __name__ == "__main__":
    main()
