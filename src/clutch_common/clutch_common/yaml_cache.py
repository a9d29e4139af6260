"""YAML data files parsed once per process: a sweep worker builds its models hundreds of
times from the same parameter, topology and lining files, and PyYAML's pure-Python parser
takes about 20 ms a file, more than a point's physics. The parse is kept per (path,
modification time, size), so an edited file is read again, and every call gets a deep copy,
so no caller can change another's data.
"""
import copy
import os
from functools import lru_cache

import yaml


def load_file(path):
    """yaml.safe_load of the file's UTF-8 text (OSError, UnicodeDecodeError and
    yaml.YAMLError as reading and parsing raise them)."""
    path = os.fspath(path)
    stat = os.stat(path)
    return copy.deepcopy(_parsed(path, stat.st_mtime_ns, stat.st_size))


@lru_cache(maxsize=64)
def _parsed(path, mtime_ns, size):
    with open(path, encoding='utf-8') as f:
        return yaml.safe_load(f.read())
