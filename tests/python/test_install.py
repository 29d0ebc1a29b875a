"""One install, both languages: the wheel carries the C++ headers and the
CMake package (found through ``python -m qdmp --cmake-dir``), warns a consumer
configured without optimisation, and the C++ API reference builds without a
Doxygen warning; every example of examples/ runs."""

import glob
import os
import shutil
import subprocess
import sys

import pytest

import qdmp

ROOT = os.path.join(os.path.dirname(__file__), "..", "..")
UNDER_MAKE_TEST = "QDMP_CORE_ONLY" in os.environ  # make test installs Doxygen and builds the examples


def test_the_wheel_carries_the_cpp_package_and_the_cli_prints_where():
    run = subprocess.run([sys.executable, "-m", "qdmp", "--cmake-dir"], capture_output=True, text=True, check=True)
    prefix = run.stdout.strip()
    assert prefix == qdmp.cmake_dir() == os.path.dirname(os.path.abspath(qdmp.__file__))
    for part in ("lib/cmake/qdmp/qdmpConfig.cmake", "lib/cmake/qdmp/qdmpConfigVersion.cmake",
                 "include/qdmp/dmp/dmp.hpp", "include/qdmp/io/model_json.hpp", "include/qdmp/version.hpp"):
        assert os.path.isfile(os.path.join(prefix, part)), part
    # the library only: the paper's application (cpp/paper) is not installed
    assert not os.path.exists(os.path.join(prefix, "include", "qdmp", "paper"))
    installed = [f for _, _, files in os.walk(os.path.join(prefix, "include")) for f in files]
    assert not {"kinesthetic_demo.hpp", "sim.hpp", "experiment.hpp"} & set(installed)
    version = open(os.path.join(prefix, "include/qdmp/version.hpp"), encoding="utf-8").read()
    assert f'"{qdmp.__version__}"' in version


def _configure(tmp_path, *flags):
    cmake = os.path.join(os.path.dirname(sys.executable), "cmake")
    if not os.path.exists(cmake):
        cmake = shutil.which("cmake")
    return subprocess.run([cmake, "-S", os.path.join(ROOT, "examples", "cpp"), "-B", str(tmp_path / "b"),
                           f"-DCMAKE_PREFIX_PATH={qdmp.cmake_dir()}", *flags], capture_output=True, text=True)


def test_a_consumer_configured_without_a_build_type_is_told_the_core_needs_optimisation(tmp_path):
    plain = _configure(tmp_path)
    assert plain.returncode == 0, plain.stderr
    assert "configured without CMAKE_BUILD_TYPE" in plain.stderr and "170 times slower" in plain.stderr
    shutil.rmtree(tmp_path / "b")
    release = _configure(tmp_path, "-DCMAKE_BUILD_TYPE=Release")
    assert release.returncode == 0 and "CMAKE_BUILD_TYPE" not in release.stderr, release.stderr


def test_the_robot_component_is_found_too(tmp_path):
    (tmp_path / "src").mkdir()
    (tmp_path / "src" / "CMakeLists.txt").write_text(
        "cmake_minimum_required(VERSION 3.18)\nproject(arm CXX)\n"
        "find_package(qdmp 0.4 REQUIRED COMPONENTS core robot)\n"
        "get_target_property(libs qdmp::robot INTERFACE_LINK_LIBRARIES)\nmessage(STATUS \"robot links: ${libs}\")\n")
    cmake = os.path.join(os.path.dirname(sys.executable), "cmake")
    run = subprocess.run([cmake if os.path.exists(cmake) else "cmake", "-S", str(tmp_path / "src"), "-B",
                          str(tmp_path / "b"), "-DCMAKE_BUILD_TYPE=Release", f"-DCMAKE_PREFIX_PATH={qdmp.cmake_dir()}"],
                         capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    assert "robot links: qdmp::core" in run.stdout and "orocos-kdl" in run.stdout


def test_the_cpp_api_reference_builds_without_a_warning(tmp_path):
    doxygen = shutil.which("doxygen")
    if doxygen is None:
        assert not UNDER_MAKE_TEST, "make test installs doxygen (Debian) for this test"
        pytest.skip("doxygen is not installed (make test installs it)")
    config = open(os.path.join(ROOT, "docs", "cpp", "Doxyfile"), encoding="utf-8").read()
    config += f"\nOUTPUT_DIRECTORY = {tmp_path}\nWARN_LOGFILE = {tmp_path / 'warnings.log'}\n"
    run = subprocess.run([doxygen, "-"], input=config, cwd=ROOT, capture_output=True, text=True)
    warnings = (tmp_path / "warnings.log").read_text() if (tmp_path / "warnings.log").exists() else ""
    assert run.returncode == 0 and not warnings.strip(), warnings + run.stderr
    page = open(tmp_path / "html" / "classqdmp_1_1DMP.html", encoding="utf-8").read()
    assert "semi-implicit Euler" in page  # the runner's header comment, as written in dmp.hpp
    assert "Start with" in open(tmp_path / "html" / "index.html", encoding="utf-8").read()


@pytest.mark.parametrize("example", sorted(glob.glob(os.path.join(ROOT, "examples", "python", "*.py"))),
                         ids=os.path.basename)
def test_every_python_example_runs(example, tmp_path):
    run = subprocess.run([sys.executable, example], cwd=tmp_path, capture_output=True, text=True,
                         env=dict(os.environ, MPLBACKEND="Agg"))
    assert run.returncode == 0, run.stderr
    assert run.stdout.strip()
