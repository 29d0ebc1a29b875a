"""Every file qdmp writes or reads leaves everything else as it was: a
regular (or new) file is replaced atomically, a character device or a pipe
with a reader is written in place, anything else is refused with an OSError
that says why; reading refuses what is not a regular file without blocking.
Device nodes are made in the test's own folder (as root), never the system's."""

import os
import stat
import subprocess
import sys
import threading

import numpy as np
import pytest
import qdmp

ROOT = hasattr(os, "geteuid") and os.geteuid() == 0
needs_root = pytest.mark.skipif(not ROOT, reason="making device nodes needs root")


@pytest.fixture(scope="module")
def model(small_demo):
    return qdmp.OrientationDMP(10).fit(small_demo.t, small_demo.q)


def _null_device(folder):
    path = folder / "null"
    os.mknod(path, 0o666 | stat.S_IFCHR, os.makedev(1, 3))  # what /dev/null is
    return path


def _writers(model, small_demo):
    """Each way qdmp writes a file, as (name, write(path))."""
    return [
        ("save", lambda p: model.save(p)),
        ("save_demo", lambda p: qdmp.data.save_demo(small_demo, p)),
        ("save_array", lambda p: qdmp._files.save_array(p, np.zeros(3))),
        ("write_text", lambda p: qdmp._files.write_text(p, "text\n")),
    ]


@needs_root
def test_a_character_device_is_written_in_place_and_stays_a_device(tmp_path, model, small_demo):
    null = _null_device(tmp_path)
    for name, write in _writers(model, small_demo):
        write(null)
        assert stat.S_ISCHR(os.lstat(null).st_mode), name
    assert sorted(p.name for p in tmp_path.iterdir()) == ["null"]  # no temporary file left


@needs_root
@pytest.mark.parametrize("kind", [stat.S_IFBLK, stat.S_IFSOCK])
def test_a_block_device_or_socket_is_refused(tmp_path, model, kind):
    node = tmp_path / "node"
    os.mknod(node, 0o666 | kind, os.makedev(259, 4095))
    with pytest.raises(OSError, match="block device|socket"):
        model.save(node)
    assert os.lstat(node).st_mode & 0o170000 == kind


def test_a_directory_is_refused(tmp_path, model):
    folder = tmp_path / "folder"
    folder.mkdir()
    with pytest.raises(OSError, match="is a directory"):
        model.save(folder)
    assert folder.is_dir() and not any(folder.iterdir())


def test_a_pipe_without_a_reader_is_refused_and_one_with_a_reader_gets_the_text(tmp_path, model):
    pipe = tmp_path / "pipe"
    os.mkfifo(pipe)
    with pytest.raises(OSError, match="nothing reads"):
        model.save(pipe)
    assert stat.S_ISFIFO(os.lstat(pipe).st_mode)
    received = []
    reader = threading.Thread(target=lambda: received.append(open(pipe, "rb").read()))
    reader.start()
    for _ in range(200):  # until the reader has the pipe open
        try:
            model.save(pipe)
            break
        except OSError:
            threading.Event().wait(0.01)
    reader.join(5)
    assert received and qdmp.io.from_json(received[0].decode()).model.tau == model.model.tau
    assert stat.S_ISFIFO(os.lstat(pipe).st_mode)


def test_reading_a_pipe_or_a_device_is_refused_without_blocking(tmp_path):
    pipe = tmp_path / "pipe"
    os.mkfifo(pipe)
    with pytest.raises(OSError, match="a pipe, not a regular file"):
        qdmp.load(pipe)
    with pytest.raises(OSError, match="not a regular file"):
        qdmp.load("/dev/null")
    with pytest.raises(OSError, match="a directory"):
        qdmp.load(tmp_path)
    for name in ("demo.csv", "demo.npy"):
        demo_pipe = tmp_path / name
        os.mkfifo(demo_pipe)
        with pytest.raises(OSError, match="not a regular file"):
            qdmp.load_demo(demo_pipe)


def test_hard_links_keep_sharing_the_file(tmp_path, model):
    first, second = tmp_path / "a.json", tmp_path / "b.json"
    first.write_text("old")
    os.link(first, second)
    model.save(second)
    assert first.read_text() == second.read_text() and os.stat(first).st_nlink == 2
    assert qdmp.load(first).model.tau == model.model.tau


def test_a_write_protected_file_is_not_written_over(tmp_path, model):
    target = tmp_path / "kept.json"
    target.write_text("keep me")
    target.chmod(0o444)
    with pytest.raises(OSError, match="write-protected"):
        model.save(target)
    assert target.read_text() == "keep me"


def test_links_are_followed_and_a_loop_is_refused(tmp_path, model):
    real = tmp_path / "real.json"
    link = tmp_path / "link.json"
    link.symlink_to(real)
    model.save(link)  # a dangling link: the file it names is created
    assert link.is_symlink() and real.is_file()
    a, b = tmp_path / "a", tmp_path / "b"
    a.symlink_to(b)
    b.symlink_to(a)
    with pytest.raises(OSError, match="loops"):
        model.save(a)
    assert a.is_symlink() and b.is_symlink()


def test_the_cli_refuses_a_directory_as_its_output_without_a_traceback(tmp_path, small_demo):
    demo = tmp_path / "demo.csv"
    qdmp.data.save_demo(small_demo, demo)
    run = subprocess.run([sys.executable, "-m", "qdmp", "fit", str(demo), "--out", str(tmp_path)],
                         capture_output=True, text=True)
    assert run.returncode != 0 and "is a directory" in run.stderr and "Traceback" not in run.stderr


@needs_root
def test_the_cli_writes_a_device_in_place(tmp_path, small_demo):
    demo = tmp_path / "demo.csv"
    qdmp.data.save_demo(small_demo, demo)
    null = _null_device(tmp_path)
    model = tmp_path / "m.json"
    for args in (["fit", str(demo), "--out", str(null)], ["fit", str(demo), "--out", str(model)],
                 ["rollout", str(model), "--out", str(null)]):
        run = subprocess.run([sys.executable, "-m", "qdmp", *args], capture_output=True, text=True)
        assert run.returncode == 0, (args, run.stderr)
        assert stat.S_ISCHR(os.lstat(null).st_mode)
