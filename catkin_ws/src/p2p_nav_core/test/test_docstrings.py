"""Every public item of the core library opens its docstring with a one-line summary.

The project's rule: "Docstrings: a one-line summary first, then the reasoning." This test
reads the sources of ``p2p_nav_core`` with :mod:`ast` (nothing is imported) and checks each
public item:

* the items: the module-level functions and classes whose name does not start with ``_``
  and, in each such class, every ``def`` (method, property, classmethod) and nested class
  whose name does not start with ``_``. Dunder methods such as ``__init__`` are therefore
  exempt, and so are dataclass and NamedTuple fields (assignments, not items), functions
  nested in functions and the methods of private classes. A property needs its own
  docstring even when the class docstring describes it;
* each item has a docstring whose first line, on the line of the opening quotes, is the
  summary: not empty and ending with a period (a sentence that runs on to the next line
  fails), and the source line that holds it fits in 100 columns;
* after the summary comes a blank line, or nothing (the end of the docstring).

A failure lists every item that breaks the rule as ``file:line Class.item: problem``,
e.g. ``geo/polyline.py:78 Polyline.length_m: no docstring`` (``file`` relative to the
package, ``line`` that of the ``def`` or ``class``).
"""
import ast
import pathlib

CORE = pathlib.Path(__file__).resolve().parents[1] / 'src' / 'p2p_nav_core'
MAX_COLUMNS = 100
_DEFS = (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)


def _public_items(body, prefix=''):
    """(node, qualified name) of the public defs in ``body`` and in its public classes."""
    for node in body:
        if not isinstance(node, _DEFS) or node.name.startswith('_'):
            continue
        yield node, prefix + node.name
        if isinstance(node, ast.ClassDef):
            yield from _public_items(node.body, prefix + node.name + '.')


def _problem(node, source_lines):
    """Why the docstring of ``node`` breaks the rule, or None when it keeps it."""
    doc = ast.get_docstring(node, clean=False)
    if doc is None:
        return 'no docstring'
    lines = doc.split('\n')
    summary = lines[0].strip()
    if not summary:
        return 'the summary is not on the line of the opening quotes'
    if not summary.endswith('.'):
        return f'the summary line does not end with a period: {summary!r}'
    first = source_lines[node.body[0].lineno - 1]
    if len(first) > MAX_COLUMNS:
        return f'the summary line is {len(first)} columns long (max {MAX_COLUMNS})'
    if len(lines) > 1 and lines[1].strip():
        return 'no blank line after the summary line'
    return None


def docstring_problems(root=CORE):
    """``file:line item: problem`` for every public item of ``root`` that breaks the rule."""
    out = []
    for path in sorted(pathlib.Path(root).rglob('*.py')):
        text = path.read_text(encoding='utf-8')
        tree = ast.parse(text, str(path))
        source_lines = text.split('\n')     # as ast counts lines (splitlines() also breaks at \f)
        for node, name in _public_items(tree.body):
            problem = _problem(node, source_lines)
            if problem:
                out.append(f'{path.relative_to(root)}:{node.lineno} {name}: {problem}')
    return out


def test_the_core_has_public_items():
    # the walk finds the library at all (a wrong CORE path would pass every check below)
    items = [name for path in CORE.rglob('*.py')
             for _, name in _public_items(ast.parse(path.read_text(encoding='utf-8')).body)]
    assert len(items) > 200
    assert 'PoseKalman.position_nis' in items


def test_every_public_item_opens_with_a_one_line_summary():
    problems = docstring_problems()
    assert not problems, '\n'.join([f'{len(problems)} docstring(s) break the rule:']
                                   + problems)


def _problems_of(source):
    tree = ast.parse(source)
    lines = source.split('\n')
    return {name: _problem(node, lines) for node, name in _public_items(tree.body)}


def test_the_rule_itself():
    got = _problems_of(
        'def ok():\n'
        '    """One line."""\n'
        'def ok_body(ts):\n'
        '    """A summary.\n\n    ``ts``: the step (s).\n    """\n'
        'def none():\n'
        '    pass\n'
        'def no_period():\n'
        '    """A summary that goes on\n    over two lines."""\n'
        'def no_blank():\n'
        '    """A summary.\n    The reasoning."""\n'
        'def late():\n'
        '    """\n    A summary.\n    """\n'
        'def _private():\n'
        '    pass\n'
        'class C:\n'
        '    """A class."""\n'
        '    x: int = 0\n'
        '    def __init__(self):\n'
        '        pass\n'
        '    @property\n'
        '    def p(self):\n'
        '        return 1\n'
        '    def long(self):\n'
        '        """' + 'x' * 90 + '."""\n'
        'class _Hidden:\n'
        '    def method(self):\n'
        '        pass\n')
    assert got['ok'] is None
    assert got['ok_body'] is None
    assert got['none'] == 'no docstring'
    assert 'period' in got['no_period']
    assert 'blank line' in got['no_blank']
    assert 'opening quotes' in got['late']
    assert got['C'] is None
    assert got['C.p'] == 'no docstring'
    assert 'columns' in got['C.long']
    assert set(got) == {'ok', 'ok_body', 'none', 'no_period', 'no_blank', 'late', 'C', 'C.p',
                        'C.long'}
