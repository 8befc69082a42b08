"""The package imports without ROS; the model_demo command works."""
from __future__ import annotations

import pathlib
import pkgutil
import subprocess
import sys

import artveh_model
from artveh_model import demo

PKG_DIR = pathlib.Path(artveh_model.__file__).parent
MODULES = sorted(m.name for m in pkgutil.iter_modules([str(PKG_DIR)]))


def test_every_module_imports_with_rclpy_unavailable():
    assert {"kinematics", "scenario", "sync", "stamps", "demo"} <= set(MODULES)
    code = (
        "import sys, importlib\n"
        "sys.modules['rclpy'] = None  # any 'import rclpy' now raises ImportError\n"
        f"sys.path.insert(0, {str(PKG_DIR.parent)!r})\n"
        f"for m in {MODULES!r}:\n"
        "    importlib.import_module('artveh_model.' + m)\n"
        "assert not [k for k in sys.modules if k.startswith('rclpy.')]\n"
        "print('ok')\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "ok"


def test_no_module_mentions_rclpy_imports():
    for path in PKG_DIR.glob("*.py"):
        text = path.read_text()
        assert "import rclpy" not in text and "from rclpy" not in text, path


def test_demo_writes_plot_and_prints_rmse(tmp_path, capsys):
    assert demo.main(["--out", str(tmp_path / "out"), "--duration", "8"]) == 0
    out = capsys.readouterr().out
    png = tmp_path / "out" / "s_curve_slip.png"
    assert png.is_file() and png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert str(png) in out and "RMSE" in out


def test_demo_without_slip_has_zero_rmse(tmp_path, capsys):
    assert demo.main(["--out", str(tmp_path), "--slip-deg", "0", "--duration", "3"]) == 0
    assert "0.0000 m" in capsys.readouterr().out


def test_demo_bad_input(tmp_path, capsys):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    assert demo.main(["--out", str(blocker / "sub")]) == 2
    assert "cannot create output directory" in capsys.readouterr().err
    for bad in (["--speed", "-1"], ["--slip-deg", "abc"], ["--dt", "0"]):
        try:
            demo.main(bad + ["--out", str(tmp_path)])
        except SystemExit as exc:
            assert exc.code == 2
        else:
            raise AssertionError(f"accepted {bad}")
