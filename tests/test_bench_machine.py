"""What a benchmark says of the machine it ran on."""
import json
import os
import subprocess
import sys

from isph_teach.bench.machine import cpu_model, describe
from isph_teach.bench.results import header
from isph_teach.bench.sweep import RUN_THREADS

TWO_PROCESSORS = """processor\t: 0
vendor_id\t: AuthenticAMD
cpu family\t: 26
model\t\t: 2
model name\t: AMD EPYC

processor\t: 1
cpu family\t: 25
model\t\t: 1
model name\t: another name
"""


def test_the_cpu_is_named_with_its_family_and_model(tmp_path):
    info = tmp_path / "cpuinfo"
    info.write_text(TWO_PROCESSORS)
    # the first processor's block: a VM that names only the brand is still told apart
    assert cpu_model(str(info)) == "AMD EPYC (family 26, model 2)"


def test_a_cpu_without_numbers_keeps_its_name(tmp_path):
    info = tmp_path / "cpuinfo"
    info.write_text("processor\t: 0\nmodel name\t: Some CPU\n")
    assert cpu_model(str(info)) == "Some CPU"


def test_the_csv_header_carries_the_numbers():
    machine = describe()
    assert machine["cpu"] == cpu_model()
    assert f"machine: {cpu_model()}, " in header("suite", machine, ["cost"])[2]


def test_a_suite_of_pooled_runs_records_the_threads_each_run_had(tmp_path):
    """The wall-impact suite runs in single-threaded workers: its machine.json says 1 even
    when the process that started it has 2 threads."""
    env = dict(os.environ, NUMBA_NUM_THREADS="2")
    subprocess.run([sys.executable, "-m", "isph_teach.bench", "impact", "--quick", "--out",
                    str(tmp_path)], check=True, env=env, capture_output=True)
    with open(tmp_path / "machine.json") as fh:
        assert json.load(fh)["numba_threads"] == RUN_THREADS == 1
