"""Message definitions (schemas) in the exact ``ros2msg`` form that rosbag2 writes.

rosbag2 (``rosbag2_cpp::LocalMessageDefinitionSource``) stores, for every topic type, the
type's own ``.msg`` text followed by each nested dependency, found recursively and
depth-first, each dependency set visited in sorted order and each type written once::

    <text of pkg/msg/Type>
    ================================================================================
    MSG: dep_pkg/Dep
    <text of dep_pkg/msg/Dep>
    ...

Dependencies are named as they are spelled in the ``.msg`` file (``std_msgs/Header``), a
type without a package is taken from the package that refers to it. This module
reproduces that byte for byte from the ``.msg`` files of the installed message packages.
"""

from __future__ import annotations

import functools
import importlib
import json
import os
import re
import sys
from pathlib import Path

DELIMITER = "=" * 80 + "\n"

# Same expressions as rosbag2: a field type at the start of a line ("foo_msgs/Bar" in
# "foo_msgs/Bar[] bar"), and the primitive types that are not dependencies.
_MSG_FIELD_TYPE_RE = re.compile(r"(?:^|\n)\s*([a-zA-Z0-9_/]+)(?:\[[^\]]*\])?\s+")
_PRIMITIVE_TYPES = frozenset(
    {
        "bool",
        "byte",
        "char",
        "float32",
        "float64",
        "int8",
        "uint8",
        "int16",
        "uint16",
        "int32",
        "uint32",
        "int64",
        "uint64",
        "string",
    }
)
_NAME = r"[a-zA-Z][a-zA-Z0-9_]*"
_TYPE_RE = re.compile(rf"^({_NAME})/(?:({_NAME})/)?({_NAME})$")
_MAX_DEPTH = 50


class SchemaNotFoundError(LookupError):
    """No ``.msg`` definition could be found for a message type."""


def split_type_name(type_name: str) -> tuple[str, str, str]:
    """Split a type name into package, namespace and type.

    Parameters
    ----------
    type_name : str
        ``pkg/msg/Type`` or ``pkg/Type`` (the namespace then defaults to ``msg``).

    Returns
    -------
    tuple of str
        ``(package, namespace, type)``.

    Raises
    ------
    ValueError
        If the name is not of either form.

    """
    match = _TYPE_RE.match(type_name)
    if not match:
        raise ValueError(f"invalid message type name: {type_name!r}")
    pkg, namespace, name = match.groups()
    return pkg, namespace or "msg", name


def normalize_type_name(type_name: str) -> str:
    """Return the full ``pkg/msg/Type`` form of a type name.

    Parameters
    ----------
    type_name : str
        ``pkg/msg/Type`` or ``pkg/Type``.

    Returns
    -------
    str
        ``pkg/namespace/Type``.

    """
    pkg, namespace, name = split_type_name(type_name)
    return f"{pkg}/{namespace}/{name}"


def _share_dirs(package: str) -> list[Path]:
    """Candidate ``share/<package>`` directories, the ament index first."""
    dirs: list[Path] = []
    try:
        from ament_index_python.packages import get_package_share_directory

        dirs.append(Path(get_package_share_directory(package)))
    except Exception:  # noqa: BLE001 - no ament index (AMENT_PREFIX_PATH unset) or unknown pkg
        pass
    prefixes = [p for p in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep) if p]
    prefixes += [sys.prefix, sys.base_prefix]
    for prefix in prefixes:
        candidate = Path(prefix) / "share" / package
        if candidate not in dirs:
            dirs.append(candidate)
    return dirs


def find_interface_file(type_name: str, extension: str = ".msg") -> Path:
    """Locate the interface file of a message type.

    Parameters
    ----------
    type_name : str
        ``pkg/msg/Type`` or ``pkg/Type``.
    extension : str
        File extension: ``.msg``, ``.idl`` or ``.json``.

    Returns
    -------
    pathlib.Path
        The file.

    Raises
    ------
    SchemaNotFoundError
        If no installed package has it.

    """
    pkg, namespace, name = split_type_name(type_name)
    for share in _share_dirs(pkg):
        candidate = share / namespace / f"{name}{extension}"
        if candidate.is_file():
            return candidate
    raise SchemaNotFoundError(f"no {extension} definition found for {type_name}")


@functools.lru_cache(maxsize=512)
def msg_text(type_name: str) -> str:
    """Return the text of a type's own ``.msg`` file, unchanged.

    Parameters
    ----------
    type_name : str
        ``pkg/msg/Type`` or ``pkg/Type``.

    Returns
    -------
    str
        The file contents.

    """
    return find_interface_file(type_name, ".msg").read_text(encoding="utf-8")


def msg_dependencies(text: str, package: str) -> list[str]:
    """Return the non-primitive field types of a ``.msg`` text, sorted, as rosbag2 finds them.

    Parameters
    ----------
    text : str
        ``.msg`` file contents.
    package : str
        Package of the message, for field types written without one.

    Returns
    -------
    list of str
        Sorted unique type names as spelled (``pkg/Type``) or qualified with ``package``.

    """
    deps: set[str] = set()
    for match in _MSG_FIELD_TYPE_RE.finditer(text):
        field_type = match.group(1)
        if field_type in _PRIMITIVE_TYPES:
            continue
        deps.add(field_type if "/" in field_type else f"{package}/{field_type}")
    # std::set<std::string> orders by bytes, which for ASCII names is Python's str order.
    return sorted(deps)


@functools.lru_cache(maxsize=512)
def full_schema_text(type_name: str) -> str:
    """Return the complete ``ros2msg`` definition rosbag2 stores for a type.

    Parameters
    ----------
    type_name : str
        Root type, normally ``pkg/msg/Type`` as recorded in the bag.

    Returns
    -------
    str
        The root ``.msg`` text, then every dependency preceded by the 80 ``=`` delimiter
        line and a ``MSG: <name>`` line.

    Raises
    ------
    SchemaNotFoundError
        If the type or one of its dependencies has no ``.msg`` file.

    """
    seen: set[str] = set()

    def append(name: str, depth: int) -> str:
        if depth <= 0:
            raise RecursionError(f"max recursion depth resolving definition of {type_name}")
        pkg, _, _ = split_type_name(name)
        text = msg_text(name)
        result = text
        for dep in msg_dependencies(text, pkg):
            # rosbag2 keys "seen" by (name as spelled, format); pkg/Type and pkg/msg/Type
            # would be distinct there too.
            if dep not in seen:
                seen.add(dep)
                result += "\n" + DELIMITER + f"MSG: {dep}\n" + append(dep, depth - 1)
        return result

    return append(type_name, _MAX_DEPTH)


def split_schema_text(schema: str) -> dict[str, str]:
    """Split a ``ros2msg`` schema text into its definitions.

    Parameters
    ----------
    schema : str
        Text as produced by :func:`full_schema_text`.

    Returns
    -------
    dict
        ``{"": root text, "pkg/Type": text, ...}``.

    """
    parts = schema.split("\n" + DELIMITER)
    out = {"": parts[0]}
    for part in parts[1:]:
        header, _, body = part.partition("\n")
        out[header.removeprefix("MSG: ").strip()] = body
    return out


@functools.lru_cache(maxsize=512)
def type_hash(type_name: str) -> str:
    """Return the ``RIHS01_...`` type description hash of a type, or ``""`` if unknown.

    The hash is read from the ``.json`` type description rosidl installs beside the
    ``.msg`` file (the same value rclpy reports in ``TopicEndpointInfo.topic_type_hash``).

    Parameters
    ----------
    type_name : str
        ``pkg/msg/Type`` or ``pkg/Type``.

    Returns
    -------
    str
        The hash string, or ``""``.

    """
    try:
        path = find_interface_file(type_name, ".json")
        data = json.loads(path.read_text(encoding="utf-8"))
    except (SchemaNotFoundError, ValueError, OSError):
        return ""
    full = normalize_type_name(type_name)
    for entry in data.get("type_hashes", []):
        if entry.get("type_name") == full:
            return str(entry.get("hash_string", ""))
    return ""


def get_message_class(type_name: str) -> type:
    """Import the Python class of a ROS message type.

    Parameters
    ----------
    type_name : str
        ``pkg/msg/Type`` or ``pkg/Type``.

    Returns
    -------
    type
        The generated message class.

    Raises
    ------
    ImportError
        If the message package is not importable.

    """
    pkg, namespace, name = split_type_name(type_name)
    module = importlib.import_module(f"{pkg}.{namespace}")
    try:
        return getattr(module, name)
    except AttributeError as exc:
        raise ImportError(f"{pkg}.{namespace} has no type {name}") from exc


def type_name_of(msg_or_class: object) -> str:
    """Return ``pkg/msg/Type`` for a message instance or class.

    Parameters
    ----------
    msg_or_class : object
        A generated ROS message instance or class.

    Returns
    -------
    str
        The full type name.

    """
    cls = msg_or_class if isinstance(msg_or_class, type) else type(msg_or_class)
    parts = cls.__module__.split(".")
    # generated modules are pkg.msg._type_name
    return f"{parts[0]}/{parts[1]}/{cls.__name__}"
