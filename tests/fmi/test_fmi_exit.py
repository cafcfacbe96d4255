"""A process that ran an FMU exits without writing into memory freed at exit.

pythonfmu 0.7.0's binary did, at every exit (docs/fmi.md, "Aborts at exit"): its Python-state
shared_ptr was freed by its atexit destructor and then reset by its ELF destructor, a decrement
at byte 8 of the freed 128-byte block. The abort that followed ("corrupted double-linked list",
in a few percent of libcosim runs under load) depended on the heap's layout; exit_probe.c finds
the write itself, in every run."""
import os
from pathlib import Path
import shutil
import subprocess
import sys
import textwrap

import pytest

PROBE = Path(__file__).with_name("exit_probe.c")
TCACHE = "glibc.malloc.tcache_count=65535"  # every freed block stays in the per-thread cache

HOSTS = {  # (imports, loaded before the early probe; body: the FMU instantiated, stepped, freed)
    "fmpy": ("from fmi_helpers import Instance", """
        u = Instance(FMU)
        u.step(0.1, 2)
        u.close()
    """),
    "libcosim": ("""
        from libcosimpy.CosimExecution import CosimExecution
        from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
        from libcosimpy.CosimSlave import CosimLocalSlave
    """, """
        log_output_level(CosimLogLevel.WARNING)
        ex = CosimExecution.from_step_size(step_size=100_000_000)
        ex.add_local_slave(CosimLocalSlave(fmu_path=FMU, instance_name="lag"))
        assert ex.step(2)
        del ex
    """),
}


@pytest.fixture(scope="module")
def probe(tmp_path_factory):
    """(early, late): the two libraries of exit_probe.c."""
    cc = os.environ.get("CC") or shutil.which("cc") or shutil.which("gcc")
    if cc is None:
        pytest.skip("no C compiler for exit_probe.c")
    out = tmp_path_factory.mktemp("probe")
    early, late = out / "probe_early.so", out / "probe_late.so"
    for target, flags in ((early, ["-DEARLY"]), (late, [])):
        subprocess.run([cc, "-shared", "-fPIC", "-O1", *flags, "-o", str(target), str(PROBE), "-ldl"], check=True)
    return early, late


@pytest.mark.parametrize("host", HOSTS)
def test_exit_writes_nothing_into_freed_memory(fmus, probe, host):
    """The host's libraries loaded, then the early probe, the FMU run and freed, the late probe."""
    early, late = probe
    imports, body = (textwrap.dedent(part) for part in HOSTS[host])
    code = (f"import ctypes\n{imports}\nctypes.CDLL({str(early)!r}, mode=ctypes.RTLD_GLOBAL)\n"
            f"FMU = {str(fmus['lag'])!r}\n{body}\nctypes.CDLL({str(late)!r})\nprint('done')\n")
    env = dict(os.environ, GLIBC_TUNABLES=TCACHE,
               PYTHONPATH=os.pathsep.join([str(Path(__file__).parent), *sys.path]))
    run = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=120)
    assert (run.returncode, run.stdout.split()[-1:]) == (0, ["done"]), run.stderr[-2000:]
