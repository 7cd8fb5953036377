"""generated/ is exactly what `make codegen` writes (committed C cannot drift from the model)."""
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def test_generated_matches_generator():
    proc = subprocess.run([sys.executable, "-m", "codegen", "--out", "generated", "--check"],
                          cwd=ROOT, capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr


def test_every_generated_source_says_where_it_came_from():
    files = [p for p in (ROOT / "generated").rglob("*") if p.suffix in (".c", ".h")]
    assert len(files) > 40
    for path in files:
        first = path.read_text().splitlines()[0]
        assert "Do not edit" in first and ("quadmpc" in first or "CasADi" in first), path.name
        assert "copied from csrc/" in first or "codegen/" in first, (path.name, first)


def test_public_and_private_headers_are_apart():
    """include/ holds what a firmware includes; the data tables, CasADi maps and math macros
    are private (src/), so they cannot leak into an includer's namespace."""
    inc = {p.name for p in (ROOT / "generated" / "include").glob("*.h")}
    src = {p.name for p in (ROOT / "generated" / "src").glob("*.h")}
    assert not any(n.endswith(("_axis_data.h", "_maps.h", "_math.h", "_geometry.h",
                               "_internal.h")) for n in inc), inc
    assert any(n.endswith("_axis_data.h") for n in src) and any(n.endswith("_maps.h")
                                                               for n in src)
    config = (ROOT / "generated" / "include" / "qmpc_f32_config.h").read_text()
    defines = [line.split()[1] for line in config.splitlines() if line.startswith("#define")]
    assert defines == ["QMPC_F32_CONFIG_H", "QMPC_F32_N", "QMPC_F32_DT"], defines


def test_demo_runs(tmp_path):
    from quadmpc_tools.demo import main

    assert main(["--out", str(tmp_path), "--duration", "2"]) == 0
    assert (tmp_path / "demo_axis.png").stat().st_size > 10_000
