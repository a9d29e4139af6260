"""Reading a YAML data file with one clear error type for every way it can be unreadable."""
from pathlib import Path

import yaml

from clutch_common import yaml_cache


def read_yaml(path, error):
    """Parsed YAML of path (parsed once per process: clutch_common.yaml_cache); raises `error` (a ValueError subclass) naming the file when it
    cannot be read, is not UTF-8 text or is not valid YAML."""
    path = Path(path)
    try:
        return yaml_cache.load_file(path)
    except OSError as exc:
        raise error(f'{path}: cannot read: {exc.strerror or exc}') from None
    except UnicodeDecodeError as exc:
        raise error(f'{path}: not UTF-8 text (byte {exc.start})') from None
    except yaml.YAMLError as exc:
        raise error(f'{path}: not valid YAML: {exc}') from None
