"""YAML data files parsed once per process: a sweep worker builds its models hundreds of
times from the same parameter, topology and lining files, and PyYAML's pure-Python parser
takes about 20 ms a file, more than a point's physics. The parse is kept per (path,
modification time, size), so an edited file is read again, and every call gets a deep copy,
so no caller can change another's data. `read` is the one rule for what a user is told
when a file cannot be read, is not UTF-8 text or is not YAML.
"""
import copy
import os
from functools import lru_cache

import yaml


class YamlFileError(ValueError):
    """A YAML file that cannot be read or parsed; .problem is one line without the path."""

    def __init__(self, path, problem):
        self.path, self.problem = path, problem
        super().__init__(f'{path}: {problem}')


def read(path, error=None):
    """load_file(path); when the file cannot be read, is not UTF-8 text (the byte) or is not
    valid YAML (its line and problem): error('<path>: <problem>') (a ValueError subclass of
    the caller's), or else YamlFileError."""
    try:
        return load_file(path)
    except OSError as exc:
        problem = f'cannot read: {exc.strerror or exc}'
    except UnicodeDecodeError as exc:
        problem = f'not UTF-8 text (byte {exc.start})'
    except yaml.YAMLError as exc:
        mark = getattr(exc, 'problem_mark', None)
        line = f'line {mark.line + 1}: ' if mark else ''
        problem = f'{line}not valid YAML ({getattr(exc, "problem", None) or exc})'
    raise (error(f'{path}: {problem}') if error else YamlFileError(path, problem)) from None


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
