"""File handling shared by ``vision`` and ``dialogue``.

* :mod:`robotio.yamlfile`: YAML validated by pydantic, with errors that name the
  file, the line and the key;
* :mod:`robotio.atomic`: crash-safe writes (temp file, fsync, rename) and
  versioned JSON documents validated on load;
* :mod:`robotio.progress`: progress bars that switch off when output is not a terminal.

It knows nothing about dialogue or vision, so both can depend on it.
"""

from robotio.atomic import (
    FormatError,
    atomic_write_bytes,
    atomic_write_text,
    read_versioned_json,
    write_versioned_json,
)
from robotio.yamlfile import (
    StrictModel,
    YamlError,
    load_yaml,
    load_yaml_model,
    validation_error_lines,
)

__all__ = [
    "FormatError",
    "StrictModel",
    "YamlError",
    "atomic_write_bytes",
    "atomic_write_text",
    "load_yaml",
    "load_yaml_model",
    "read_versioned_json",
    "validation_error_lines",
    "write_versioned_json",
]
