"""The test harness's process logs (harness.ProcessGroup): reading a running process's
output, as the node tests do while they wait for a line, loses none of it."""
import sys


def test_reading_a_running_process_output_keeps_every_line(processes):
    """A child writing 20000 lines while its output is read again and again: the log is whole.
    With the log opened for writing rather than appending, a read's seek to 0 moved the
    offset the child shares, and its next lines overwrote the log's beginning (this test
    failed 3 of 3 runs; a node test once missed its "recording to" line that way)."""
    lines = 20000
    proc = processes.spawn('writer', [sys.executable, '-u', '-c',
                                      f'print("first line")\nfor i in range({lines}): print("line", i)'])
    while proc.poll() is None:
        processes.output(proc)
    assert proc.wait(30) == 0
    text = processes.output(proc)
    assert text.startswith('first line\n'), text[:200]
    assert text.splitlines() == ['first line'] + [f'line {i}' for i in range(lines)]
