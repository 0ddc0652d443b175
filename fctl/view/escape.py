"""The only two ways a value reaches ``view.html``: as HTML text, or as JSON in a script element.

Every value from a run (its folder's name, the mission, world and profile names, mode, guard and
event strings, anything in scene.json or trajectory.csv) is hostile text as far as the page is
concerned: a folder can be named ``</script><script>...``. ``fill`` puts the escaped values into
the template in one pass, so a value that contains a placeholder (``{{data}}``) is never expanded.

Typical use::

    fill(template, title=html_text(name), data=json_for_script(data))
"""

from __future__ import annotations

import html
import json
import re
from typing import Any

# In a script element the HTML tokenizer, not JSON, decides where the element ends: "</script"
# ends it, and "<!--" followed by "<script" puts it in the double-escaped state where the real
# "</script>" no longer does (the rest of the page becomes script text: a blank page). "&" and
# ">" are escaped with "<" so no HTML-aware reader finds markup or entities in the block.
# U+2028/2029 end a line in pre-2019 JavaScript. "\uXXXX" is the same string to JSON.parse.
_SCRIPT_JSON = str.maketrans(
    {"<": "\\u003c", ">": "\\u003e", "&": "\\u0026", "\u2028": "\\u2028", "\u2029": "\\u2029"}
)
_PLACEHOLDER = re.compile(r"\{\{(\w+)\}\}")


def html_text(value: str) -> str:
    """``value`` as HTML text, safe in element content and in a quoted attribute."""
    # A folder name read from disk may hold lone surrogates (undecodable bytes): the page is
    # UTF-8, so they are shown as "?" instead of failing the write.
    printable = value.encode("utf-8", "replace").decode("utf-8")
    return html.escape(printable, quote=True)


def json_for_script(data: Any) -> str:
    """``data`` as JSON text that cannot end, or change the parsing of, its script element."""
    # ensure_ascii: every non-ASCII character (lone surrogates included) as a \u escape.
    text = json.dumps(data, separators=(",", ":"), allow_nan=False, ensure_ascii=True)
    return text.translate(_SCRIPT_JSON)


def fill(template: str, **values: str) -> str:
    """Replace each ``{{name}}`` of ``template`` by ``values[name]``, in a single pass.

    The values are already escaped for where they go; what they contain is never read again.
    """
    missing = sorted(set(_PLACEHOLDER.findall(template)) - set(values))
    if missing:
        raise KeyError(f"the page template has no value for {', '.join(missing)}")
    return _PLACEHOLDER.sub(lambda m: values[m.group(1)], template)
