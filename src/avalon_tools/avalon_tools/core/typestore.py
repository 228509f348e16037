"""Moved to `avalon_common.core.typestore` (drivers use it too); kept as a re-export for
older importers (bench/bags_bench.py)."""
from avalon_common.core.typestore import (AVALON_MSGS, TypeDefinition, TypeDefinitionError, TypeRegistry,
                                          ament_prefixes, class_msg_text, class_type_name,
                                          deserialize_lenient, find_msg_file, normalize_type)

__all__ = ["AVALON_MSGS", "TypeDefinition", "TypeDefinitionError", "TypeRegistry", "ament_prefixes",
           "class_msg_text", "class_type_name", "deserialize_lenient", "find_msg_file", "normalize_type"]
