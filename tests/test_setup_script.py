"""scripts/setup.sh on a fresh machine: the packages it asks for, and a half-made .venv rebuilt.

The script's steps are bash functions (sourcing it runs nothing), so each is run here on its
own, with fake `dpkg-query`/`python` where the point is the decision, never apt-get itself.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SETUP = ROOT / "scripts" / "setup.sh"


def _bash(
    script: str, cwd: Path, env: dict[str, str] | None = None
) -> subprocess.CompletedProcess[str]:
    """Run ``script`` in bash after sourcing setup.sh."""
    return subprocess.run(
        ["bash", "-c", f'source "{SETUP}"\n{script}'],
        cwd=cwd, capture_output=True, text=True, check=False, env={**os.environ, **(env or {})},
    )  # fmt: skip


def _fake(path: Path, body: str) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("#!/usr/bin/env bash\n" + body + "\n")
    path.chmod(0o755)
    return path


@pytest.mark.parametrize("script", sorted((ROOT / "scripts").glob("*.sh")), ids=lambda p: p.name)
def test_every_script_parses(script: Path) -> None:
    res = subprocess.run(["bash", "-n", str(script)], capture_output=True, text=True, check=False)
    assert res.returncode == 0, res.stderr


def test_sourcing_the_setup_runs_nothing(tmp_path: Path) -> None:
    res = _bash("type ensure_venv >/dev/null && echo defined", tmp_path)
    assert res.returncode == 0 and res.stdout == "defined\n" and res.stderr == ""
    assert list(tmp_path.iterdir()) == []


def test_a_machine_without_python_gets_python3_python3_venv_and_libatomic1(tmp_path: Path) -> None:
    res = _bash('wanted_packages ""', tmp_path)
    wanted = res.stdout.split()
    assert {"python3", "python3-venv", "libatomic1", "libegl1", "libgomp1"} <= set(wanted)
    assert "chromium" not in wanted


def test_a_python_without_ensurepip_gets_python3_venv(tmp_path: Path) -> None:
    py = _fake(tmp_path / "bin" / "python3", 'case "$*" in *ensurepip*) exit 1;; esac; exit 0')
    wanted = _bash(f'wanted_packages "{py}"', tmp_path).stdout.split()
    assert "python3-venv" in wanted and "python3" not in wanted


def test_a_complete_python_needs_no_python_package_and_browser_adds_chromium(
    tmp_path: Path,
) -> None:
    res = _bash(f'wanted_packages "{sys.executable}"', tmp_path, {"SURFSTUDY_BROWSER": "1"})
    wanted = res.stdout.split()
    assert "python3" not in wanted and "python3-venv" not in wanted
    assert {"chromium", "fonts-dejavu-core", "libatomic1"} <= set(wanted)


def test_missing_packages_are_those_dpkg_does_not_list_as_installed(tmp_path: Path) -> None:
    _fake(tmp_path / "bin" / "dpkg-query",
          'case "${@: -1}" in libgl1|python3) echo -n "install ok installed";; *) exit 1;; esac')  # fmt: skip
    path = f"{tmp_path / 'bin'}:{os.environ['PATH']}"
    res = _bash("missing_packages libgl1 libatomic1 python3 python3-venv", tmp_path, {"PATH": path})
    assert res.stdout.split() == ["libatomic1", "python3-venv"]


def test_without_root_the_apt_line_is_printed_and_the_setup_stops(tmp_path: Path) -> None:
    res = _bash("id() { echo 1000; }\ninstall_packages python3 libatomic1", tmp_path)
    assert res.returncode == 1
    assert "sudo apt-get update && sudo apt-get install -y python3 libatomic1" in res.stderr


def test_an_old_python_is_not_taken(tmp_path: Path) -> None:
    _fake(tmp_path / "bin" / "python3", "exit 1")  # sys.version_info < (3, 11) -> status 1
    res = _bash("find_python", tmp_path, {"PATH": f"{tmp_path / 'bin'}:/usr/bin:/bin"})
    found = res.stdout.strip()
    assert found != str(tmp_path / "bin" / "python3")


def test_a_half_made_venv_without_pip_is_rebuilt(tmp_path: Path) -> None:
    venv = tmp_path / ".venv"
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(venv)], check=True)
    assert (venv / "bin" / "python").exists()  # the state `python3 -m venv` leaves on Debian
    assert _bash(f'venv_is_usable "{venv}"', tmp_path).returncode == 1
    # a stand-in for `python3 -m venv DIR` that makes a venv whose python (and pip) answer; the
    # real one installs pip with ensurepip, which takes half a minute on this machine
    py = _fake(tmp_path / "bin" / "python3",
               'mkdir -p "$3/bin" && printf "#!/bin/sh\\nexit 0\\n" > "$3/bin/python" '
               '&& chmod +x "$3/bin/python"')  # fmt: skip
    res = _bash(f'ensure_venv "{py}" "{venv}"', tmp_path)
    assert res.returncode == 0, res.stderr
    assert "is incomplete (no pip" in res.stderr and "rebuilding it" in res.stderr
    assert not (venv / "pyvenv.cfg").exists()  # the old venv was removed, not patched
    assert _bash(f'venv_is_usable "{venv}"', tmp_path).returncode == 0


@pytest.mark.skipif(sys.prefix == sys.base_prefix, reason="the tests do not run in a venv")
def test_a_usable_venv_is_kept(tmp_path: Path) -> None:
    venv = Path(sys.executable).parents[1]  # the venv running these tests has pip
    res = _bash(f'ensure_venv /nonexistent/python "{venv}"', tmp_path)
    assert res.returncode == 0 and res.stderr == ""


def test_a_failed_venv_creation_leaves_no_half_made_venv_and_names_python3_venv(
    tmp_path: Path,
) -> None:
    # like Debian's python3 without python3-venv: a python in .venv/bin, then an error
    py = _fake(tmp_path / "bin" / "python3", 'mkdir -p "$3/bin" && touch "$3/bin/python"; exit 1')
    venv = tmp_path / ".venv"
    res = _bash(f'ensure_venv "{py}" "{venv}"', tmp_path)
    assert res.returncode == 1
    assert not venv.exists()
    assert "install python3-venv (sudo apt-get install -y python3-venv)" in res.stderr
