"""DDS exposure (docs/security.md): env.sh keeps discovery on localhost unless the caller
chose otherwise, and the Fast DDS of the PyPI wheels has no DDS-Security — a node asked
to run secured fails with Fast DDS's own message. If a future wheel gains security, the
second test fails: then add the secured talker/listener test that docs/security.md defers.
"""
import os
import subprocess
import sys
from pathlib import Path

import pytest

from harness import REPO

ENCLAVE_FILES = ('identity_ca.cert.pem', 'cert.pem', 'key.pem', 'permissions_ca.cert.pem',
                 'governance.p7s', 'permissions.p7s')
SECURITY_PLUGINS = (b'DDS:Auth:PKI-DH', b'DDS:Crypto:AES-GCM-GMAC', b'DDS:Access:Permissions')


def discovery_range_after_env_sh(preset):
    env = {k: v for k, v in os.environ.items() if k != 'ROS_AUTOMATIC_DISCOVERY_RANGE'}
    if preset is not None:
        env['ROS_AUTOMATIC_DISCOVERY_RANGE'] = preset
    result = subprocess.run(['bash', '-c', 'source scripts/env.sh --no-install && '
                             'echo "$ROS_AUTOMATIC_DISCOVERY_RANGE"'],
                            cwd=REPO, env=env, capture_output=True, text=True, timeout=30)
    assert result.returncode == 0, result.stderr
    return result.stdout.strip()


def test_env_sh_keeps_discovery_on_localhost_unless_opened_on_purpose():
    assert discovery_range_after_env_sh(None) == 'LOCALHOST'
    assert discovery_range_after_env_sh('SUBNET') == 'SUBNET'


@pytest.mark.ros
def test_the_wheels_fast_dds_has_no_dds_security(tmp_path):
    library = Path(sys.prefix) / 'lib' / 'libfastrtps.so.2.14.5'
    assert library.exists(), 'the wheels moved: update docs/security.md'
    binary = library.read_bytes()
    assert not any(plugin in binary for plugin in SECURITY_PLUGINS)

    enclave = tmp_path / 'keystore' / 'enclaves' / 'clutch'
    enclave.mkdir(parents=True)
    for name in ENCLAVE_FILES:
        (enclave / name).write_text('placeholder\n')
    env = {**os.environ, 'ROS_SECURITY_KEYSTORE': str(tmp_path / 'keystore'),
           'ROS_SECURITY_ENCLAVE_OVERRIDE': '/clutch', 'ROS_SECURITY_ENABLE': 'true',
           'ROS_SECURITY_STRATEGY': 'Enforce'}
    probe = ('import rclpy\nrclpy.init()\n'
             'try:\n    rclpy.create_node("secure_probe")\n    print("SECURED NODE CREATED")\n'
             'except Exception as error:\n    print("REFUSED", error)\n')
    result = subprocess.run([sys.executable, '-c', probe], env=env, capture_output=True,
                            text=True, timeout=60)
    assert 'REFUSED' in result.stdout, result.stdout + result.stderr
    assert "doesn't have the security libraries" in result.stdout
