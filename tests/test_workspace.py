"""The workspace: every executable the README promises resolves like `ros2 run` does."""
import os
import re

import pytest
from ament_index_python.packages import get_package_prefix, get_resource

from harness import REPO

PACKAGES = ['clutch_msgs', 'clutch_dynamics', 'clutch_thermal', 'clutch_driver_input',
            'clutch_bag', 'clutch_bringup']


def readme_executables():
    text = (REPO / 'README.md').read_text()
    return sorted(set(re.findall(r'ros2 run (\w+) (\w+)', text)))


def test_every_package_is_in_the_ament_index():
    for package in PACKAGES:
        content, _ = get_resource('packages', package)
        assert content is not None


def test_readme_promises_executables():
    assert ('clutch_dynamics', 'dynamics_node') in readme_executables()


def test_every_promised_executable_resolves_like_ros2_run():
    for package, name in readme_executables():
        path = os.path.join(get_package_prefix(package), 'lib', package, name)
        assert os.path.isfile(path), f'ros2 run {package} {name}: {path} missing'
        assert os.access(path, os.X_OK), f'ros2 run {package} {name}: {path} not executable'


@pytest.mark.ros
def test_the_pypi_tools_run_by_name_from_any_directory(tmp_path):
    """`source scripts/env.sh` (by its absolute path, from elsewhere) and run_suite / inspect
    work as the README writes them, in a directory that is not the repository: a short
    lockstep run records its bag below that directory."""
    import subprocess
    env = {key: value for key, value in os.environ.items()
           if key in ('HOME', 'ROS_DOMAIN_ID', 'ROS_AUTOMATIC_DISCOVERY_RANGE', 'RMW_IMPLEMENTATION')}
    env['PATH'] = '/usr/bin:/bin'
    script = (f'source {REPO}/scripts/env.sh && cd {tmp_path} && '
              'run_suite short_test --name here && inspect info bags/here')
    done = subprocess.run(['bash', '-c', script], env=env, cwd=tmp_path, capture_output=True,
                          text=True, timeout=240)
    assert done.returncode == 0, done.stdout + done.stderr
    assert (tmp_path / 'bags' / 'here' / 'metadata.yaml').is_file()
    assert 'Topic: /clutch_contact' in done.stdout


def test_every_link_of_the_readme_and_the_docs_names_a_file_of_the_repository():
    documents = [REPO / 'README.md', *sorted((REPO / 'docs').glob('*.md'))]
    for document in documents:
        for target in re.findall(r'\]\(([^)#\s]+)(?:#[^)]*)?\)', document.read_text()):
            if '://' in target:
                continue
            assert (document.parent / target).exists(), f'{document.name}: link to {target} missing'
