"""Reading a YAML data file with one clear error type for every way it can be unreadable."""
from pathlib import Path

import yaml


def read_yaml(path, error):
    """Parsed YAML of path; raises `error` (a ValueError subclass) naming the file when it
    cannot be read, is not UTF-8 text or is not valid YAML."""
    path = Path(path)
    try:
        return yaml.safe_load(path.read_text(encoding='utf-8'))
    except OSError as exc:
        raise error(f'{path}: cannot read: {exc.strerror or exc}') from None
    except UnicodeDecodeError as exc:
        raise error(f'{path}: not UTF-8 text (byte {exc.start})') from None
    except yaml.YAMLError as exc:
        raise error(f'{path}: not valid YAML: {exc}') from None
