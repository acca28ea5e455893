"""MkDocs hook: the command-line reference (docs/cli.md) from the commands' own help texts."""
import re


def _help(args):
    import subprocess
    import sys
    from pathlib import Path

    exe = Path(sys.executable).with_name("mitsuba-ir")
    out = subprocess.run([str(exe), *args, "--help"], capture_output=True, text=True, timeout=120,
                         env={"COLUMNS": "100", "PATH": ""})
    if out.returncode != 0:
        raise RuntimeError(f"mitsuba-ir {' '.join(args)} --help failed: {out.stderr}")
    return out.stdout.rstrip()


def on_page_markdown(markdown, page, config, files):
    if page.file.src_uri != "cli.md":
        return markdown
    top = _help([])
    names = re.findall(r"^  (\w+)\s{2,}", top.split("Commands:", 1)[1], flags=re.M)
    parts = ["## mitsuba-ir", "", "```text", top, "```", ""]
    for n in names:
        parts += [f"## mitsuba-ir {n}", "", "```text", _help([n]), "```", ""]
    return markdown.replace("<!-- mitsuba-ir-cli -->", "\n".join(parts))
