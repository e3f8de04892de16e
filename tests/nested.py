"""Helpers the fuzz tests share: walking and addressing nested YAML data."""

YAML_NOISE = list(":[]{}-#&*!|>'\"\t%@`,?\n ") + ["\u00e9", "\x00", "\ufeff"]


def tree_paths(node, prefix=()):
    """Every non-root location in nested dicts and lists."""
    items = node.items() if isinstance(node, dict) else enumerate(node) if isinstance(node, list) else ()
    for key, child in items:
        yield prefix + (key,)
        yield from tree_paths(child, prefix + (key,))


def node_at(data, path):
    for key in path:
        data = data[key]
    return data
