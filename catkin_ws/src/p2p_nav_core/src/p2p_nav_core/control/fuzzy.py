"""Mamdani fuzzy inference from MATLAB ``.fis`` files (the authors' Fuzzy PID systems).

Implements what the authors' two systems use, exactly as MATLAB's ``evalfis`` does for
them: ``trimf`` and ``trapmf`` memberships, AND = min, OR = max, implication = min,
aggregation = max, centroid defuzzification over the output's Range sampled at 101
points (MATLAB's default ``NumSamplePoints``). Inputs outside their Range are clipped to
it, as ``evalfis`` does. Anything else in a file (other methods, other membership
shapes) is refused with the file, line and reason rather than silently approximated.
"""
from dataclasses import dataclass
import os
import re

import numpy as np

NUM_SAMPLE_POINTS = 101


class FisError(ValueError):
    """A .fis file this implementation cannot evaluate faithfully."""


def trimf(x, a, b, c):
    """Triangle with feet a, c and peak b (MATLAB trimf, degenerate sides allowed)."""
    x = np.asarray(x, dtype=float)
    y = np.zeros_like(x)
    if a != b:
        m = (a < x) & (x < b)
        y[m] = (x[m] - a) / (b - a)
    if b != c:
        m = (b < x) & (x < c)
        y[m] = (c - x[m]) / (c - b)
    y[x == b] = 1.0
    return y


def trapmf(x, a, b, c, d):
    """Trapezoid with feet a, d and shoulders b, c (MATLAB trapmf)."""
    x = np.asarray(x, dtype=float)
    y = np.zeros_like(x)
    if a != b:
        m = (a < x) & (x < b)
        y[m] = (x[m] - a) / (b - a)
    y[(b <= x) & (x <= c)] = 1.0
    if c != d:
        m = (c < x) & (x < d)
        y[m] = (d - x[m]) / (d - c)
    return y


_SHAPES = {'trimf': (trimf, 3), 'trapmf': (trapmf, 4)}


@dataclass(frozen=True)
class MembershipFunction:
    """A named membership function: its ``shape`` (trimf or trapmf) and ``params``."""

    name: str
    shape: str
    params: tuple

    def __call__(self, x):
        fn, _ = _SHAPES[self.shape]
        return fn(x, *self.params)

    def degree(self, x):
        """Membership of one float (the same values as ``__call__``, without numpy)."""
        p = self.params
        if self.shape == 'trimf':
            a, b, c = p
            if x == b:
                return 1.0
            if a < x < b:
                return (x - a) / (b - a)
            if b < x < c:
                return (c - x) / (c - b)
            return 0.0
        a, b, c, d = p
        if b <= x <= c:
            return 1.0
        if a < x < b:
            return (x - a) / (b - a)
        if c < x < d:
            return (d - x) / (d - c)
        return 0.0


@dataclass(frozen=True)
class Variable:
    """An input or output variable: its name, ``range`` (lo, hi) and membership functions."""

    name: str
    range: tuple
    mfs: tuple


@dataclass(frozen=True)
class Rule:
    """One rule of a .fis file: the membership indices, the weight and the connective."""

    antecedent: tuple     # MF index (1-based, 0 = don't care, negative = NOT) per input
    consequent: tuple     # MF index per output
    weight: float
    connective: int       # 1 = AND, 2 = OR


class FuzzySystem:
    """A Mamdani system; call :meth:`evaluate` with one value per input."""

    def __init__(self, name, inputs, outputs, rules, source='<fis>'):
        self.name = name
        self.inputs = tuple(inputs)
        self.outputs = tuple(outputs)
        self.rules = tuple(rules)
        self.source = source
        self._grids = [np.linspace(v.range[0], v.range[1], NUM_SAMPLE_POINTS) for v in outputs]
        self._out_mf = [[mf(g) for mf in v.mfs] for v, g in zip(outputs, self._grids)]

    def firing_strengths(self, *values):
        """The firing strength of every rule, its weight applied, for one value per input.

        Inputs are clipped to their Range; a negative index (NOT) takes 1 - mu, a 0 (don't
        care) is left out, and a rule left without any term fires 0.
        """
        if len(values) != len(self.inputs):
            raise ValueError(f'{self.name}: expected {len(self.inputs)} inputs, got {len(values)}')
        degrees = []
        for var, x in zip(self.inputs, values):
            if not np.isfinite(x):
                raise ValueError(f'{self.name}: input {var.name} is not finite')
            x = min(max(float(x), var.range[0]), var.range[1])
            degrees.append([mf.degree(x) for mf in var.mfs])
        strengths = []
        for rule in self.rules:
            terms = []
            for i, idx in enumerate(rule.antecedent):
                if idx == 0:
                    continue
                mu = degrees[i][abs(idx) - 1]
                terms.append(1.0 - mu if idx < 0 else mu)
            if not terms:
                w = 0.0
            elif rule.connective == 1:
                w = min(terms)
            else:
                w = max(terms)
            strengths.append(w * rule.weight)
        return strengths

    def evaluate(self, *values):
        """Crisp outputs (a tuple, one per output variable)."""
        strengths = self.firing_strengths(*values)
        result = []
        for k, (var, grid) in enumerate(zip(self.outputs, self._grids)):
            agg = np.zeros_like(grid)
            for rule, w in zip(self.rules, strengths):
                idx = rule.consequent[k]
                if idx == 0 or w <= 0.0:
                    continue
                mf = self._out_mf[k][abs(idx) - 1]
                if idx < 0:
                    mf = 1.0 - mf
                agg = np.maximum(agg, np.minimum(w, mf))
            total = agg.sum()
            if total <= 0.0:
                # MATLAB returns the middle of the range when no rule fires.
                result.append(0.5 * (var.range[0] + var.range[1]))
            else:
                result.append(float((agg * grid).sum() / total))
        return tuple(result)


_KV = re.compile(r"^\s*(\w+)\s*=\s*(.*?)\s*$")
_MF = re.compile(r"^'([^']*)'\s*:\s*'(\w+)'\s*,\s*\[([^\]]*)\]$")


def _numbers(text, path, lineno):
    try:
        return tuple(float(v) for v in text.strip('[]').replace(',', ' ').split())
    except ValueError:
        raise FisError(f'{path}:{lineno}: not a list of numbers: {text!r}') from None


def parse_fis(text, path='<fis>'):
    """Parse the text of a MATLAB .fis file into a :class:`FuzzySystem`."""
    sections = {}
    order = []
    current = None
    for lineno, raw in enumerate(text.splitlines(), start=1):
        line = raw.strip()
        if not line or line.startswith('%') or line.startswith('#'):
            continue
        if line.startswith('[') and line.endswith(']'):
            current = line[1:-1]
            sections[current] = {'__lines__': []}
            order.append(current)
            continue
        if current is None:
            raise FisError(f'{path}:{lineno}: text before the first [section]')
        if current == 'Rules':
            sections[current]['__lines__'].append((lineno, line))
            continue
        m = _KV.match(line)
        if not m:
            raise FisError(f'{path}:{lineno}: expected key=value, got {line!r}')
        sections[current][m.group(1)] = (lineno, m.group(2))
    if 'System' not in sections:
        raise FisError(f'{path}: no [System] section')
    system = sections['System']

    def sval(key, sec=system, secname='System'):
        if key not in sec:
            raise FisError(f'{path}: [{secname}] has no {key}')
        return sec[key][1].strip("'")

    expect = {'Type': 'mamdani', 'AndMethod': 'min', 'OrMethod': 'max', 'ImpMethod': 'min',
              'AggMethod': 'max', 'DefuzzMethod': 'centroid'}
    for key, want in expect.items():
        got = sval(key)
        if got != want:
            raise FisError(f'{path}:{system[key][0]}: {key}={got!r} is not supported '
                           f'(only {want!r})')

    def variables(prefix, count):
        out = []
        for i in range(1, count + 1):
            name = f'{prefix}{i}'
            if name not in sections:
                raise FisError(f'{path}: missing section [{name}]')
            sec = sections[name]
            lo_hi = _numbers(sval('Range', sec, name), path, sec['Range'][0])
            if len(lo_hi) != 2 or not lo_hi[0] < lo_hi[1]:
                raise FisError(f'{path}:{sec["Range"][0]}: Range must be [lo hi] with lo < hi')
            mfs = []
            for j in range(1, int(sval('NumMFs', sec, name)) + 1):
                key = f'MF{j}'
                if key not in sec:
                    raise FisError(f'{path}: [{name}] has no {key}')
                lineno, value = sec[key]
                m = _MF.match(value)
                if not m:
                    raise FisError(f'{path}:{lineno}: cannot read membership {value!r}')
                shape = m.group(2)
                params = _numbers(m.group(3), path, lineno)
                if shape not in _SHAPES:
                    raise FisError(f'{path}:{lineno}: membership shape {shape!r} not supported')
                if len(params) != _SHAPES[shape][1] or list(params) != sorted(params):
                    raise FisError(f'{path}:{lineno}: {shape} needs {_SHAPES[shape][1]} '
                                   f'ascending parameters, got {params}')
                mfs.append(MembershipFunction(m.group(1), shape, params))
            out.append(Variable(sval('Name', sec, name), lo_hi, tuple(mfs)))
        return out

    n_in = int(sval('NumInputs'))
    n_out = int(sval('NumOutputs'))
    inputs = variables('Input', n_in)
    outputs = variables('Output', n_out)
    rules = []
    for lineno, line in sections.get('Rules', {'__lines__': []})['__lines__']:
        m = re.match(r'^([-\d\s]+),([-\d\s]+)\(([\d.]+)\)\s*:\s*(\d)$', line)
        if not m:
            raise FisError(f'{path}:{lineno}: cannot read rule {line!r}')
        ante = tuple(int(v) for v in m.group(1).split())
        cons = tuple(int(v) for v in m.group(2).split())
        if len(ante) != n_in or len(cons) != n_out:
            raise FisError(f'{path}:{lineno}: rule needs {n_in} inputs and {n_out} outputs')
        for idx, var in list(zip(ante, inputs)) + list(zip(cons, outputs)):
            if abs(idx) > len(var.mfs):
                raise FisError(f'{path}:{lineno}: {var.name} has no membership {abs(idx)}')
        rules.append(Rule(ante, cons, float(m.group(3)), int(m.group(4))))
    declared = int(sval('NumRules'))
    if declared != len(rules):
        raise FisError(f'{path}: NumRules={declared} but {len(rules)} rules listed')
    return FuzzySystem(sval('Name'), inputs, outputs, rules, path)


def load_fis(path):
    """Read a .fis file (see :func:`parse_fis`)."""
    path = os.fspath(path)
    try:
        with open(path, encoding='utf-8') as f:
            text = f.read()
    except (OSError, UnicodeDecodeError) as e:
        raise FisError(f'{path}: cannot read: {e}') from None
    return parse_fis(text, path)


def builtin_fis_path(name):
    """Path of one of the authors' systems shipped with the library.

    ``name``: ``fuzzypidomega.fis`` or ``fuzzypidspeed.fis``.
    """
    return os.path.join(os.path.dirname(os.path.abspath(__file__)), 'fis', name)
