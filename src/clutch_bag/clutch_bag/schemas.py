"""Message definitions and type hashes for rosbag2 MCAP schemas, from the ament index.

rosbag2 (Jazzy, ``rosbag2_storage_mcap``) stores each type as a ``ros2msg`` schema whose
text is the type's ``.msg`` file followed, for every type it depends on (transitively,
depth first, dependencies of one type in sorted order, each once), by a separator line of
80 ``=``, a line ``MSG: pkg/Type`` and that type's ``.msg`` text. This module rebuilds
exactly that text from the installed ``share/<pkg>/msg/<Type>.msg`` files, so readers
(rosbags, mcap-ros2-support, Foxglove) can decode the bag without the packages.

No rclpy here: only ament_index_python and the files it points at.
"""
import json
import re
from functools import lru_cache
from pathlib import Path

from ament_index_python.packages import PackageNotFoundError, get_package_share_directory

SEPARATOR = '=' * 80
PRIMITIVE_TYPES = frozenset({
    'bool', 'byte', 'char', 'float32', 'float64', 'int8', 'uint8', 'int16', 'uint16',
    'int32', 'uint32', 'int64', 'uint64', 'string', 'wstring',
})
_ARRAY_OR_BOUND = re.compile(r'(\[[^\]]*\]|<=\d+)')


class SchemaError(LookupError):
    """A message type whose definition cannot be found or parsed."""


def split_type_name(type_name):
    """``'pkg/msg/Type'`` or ``'pkg/Type'`` → ``('pkg', 'Type')``."""
    parts = type_name.split('/')
    if len(parts) == 3 and parts[1] == 'msg':
        return parts[0], parts[2]
    if len(parts) == 2:
        return parts[0], parts[1]
    raise SchemaError(f'not a message type name: {type_name!r} (expected pkg/msg/Type)')


def _share_file(package, relative):
    try:
        share = Path(get_package_share_directory(package))
    except PackageNotFoundError as error:
        raise SchemaError(f'package {package!r} is not in the ament index') from error
    path = share / relative
    if not path.is_file():
        raise SchemaError(f'{path} does not exist')
    return path


@lru_cache(maxsize=None)
def msg_text(package, type_short):
    """The installed ``.msg`` text of ``package/type_short`` (unchanged, comments kept)."""
    return _share_file(package, f'msg/{type_short}.msg').read_text(encoding='utf-8')


def field_dependencies(package, text):
    """Sorted ``pkg/Type`` names of the non-primitive field types of one ``.msg`` text.

    Unqualified type names refer to the same package; constants are skipped.
    """
    deps = set()
    for line in text.splitlines():
        line = line.split('#', 1)[0].strip()
        if not line:
            continue
        tokens = line.split()
        is_constant = len(tokens) >= 2 and (
            '=' in tokens[1] or (len(tokens) > 2 and tokens[2].startswith('=')))
        field_type = _ARRAY_OR_BOUND.sub('', tokens[0])
        if len(tokens) < 2 or is_constant or field_type in PRIMITIVE_TYPES:
            continue
        if '/' in field_type:
            dep_package, dep_type = split_type_name(field_type)
        elif field_type == 'Header':
            dep_package, dep_type = 'std_msgs', 'Header'
        else:
            dep_package, dep_type = package, field_type
        deps.add(f'{dep_package}/{dep_type}')
    return sorted(deps)


@lru_cache(maxsize=None)
def full_definition(type_name):
    """The rosbag2 ``ros2msg`` schema text of ``type_name`` (``pkg/msg/Type``)."""
    package, type_short = split_type_name(type_name)
    parts = [msg_text(package, type_short)]
    seen = set()

    def visit(dep_package, text):
        for dep in field_dependencies(dep_package, text):
            if dep in seen:
                continue
            seen.add(dep)
            dep_pkg, dep_type = dep.split('/')
            dep_text = msg_text(dep_pkg, dep_type)
            parts.append(f'\n{SEPARATOR}\nMSG: {dep}\n{dep_text}')
            visit(dep_pkg, dep_text)

    visit(package, parts[0])
    return ''.join(parts)


@lru_cache(maxsize=None)
def installed_type_hash(type_name):
    """``RIHS01_…`` hash of ``type_name`` from its installed ``.json`` type description."""
    package, type_short = split_type_name(type_name)
    try:
        doc = json.loads(_share_file(package, f'msg/{type_short}.json').read_text('utf-8'))
    except (SchemaError, ValueError):
        return ''
    full = f'{package}/msg/{type_short}'
    for entry in doc.get('type_hashes', []):
        if entry.get('type_name') == full:
            return entry.get('hash_string', '')
    return ''
