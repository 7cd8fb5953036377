"""generated/ is exactly what `make codegen` writes (committed C cannot drift from the model)."""
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def test_generated_matches_generator():
    proc = subprocess.run([sys.executable, "-m", "codegen", "--out", "generated", "--check"],
                          cwd=ROOT, capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr


def test_every_generated_source_has_banner():
    for path in (ROOT / "generated").iterdir():
        if path.suffix in (".c", ".h"):
            assert "generated — do not edit" in path.read_text().splitlines()[0], path.name


def test_demo_runs(tmp_path):
    from quadmpc.demo import main

    assert main(["--out", str(tmp_path), "--duration", "2"]) == 0
    assert (tmp_path / "demo_axis.png").stat().st_size > 10_000
