"""A generated corpus of bad waypoint files (issue 7, files and parameters).

Each file is an excerpt of the authors' track_18mm_line.csv (real lines), written with a
random but valid layout (separator ``,``/space/tab, LF or CRLF, optional UTF-8 BOM, comment
and blank lines, comments holding exotic line-break characters such as form feed or
U+2028 that editors do not count as line ends), with ONE fault injected at a random line.
Deterministic (fixed seed). For every file: ``load_waypoints`` raises ``WaypointError``
(never anything else), ``str(e)`` starts with ``path:line:`` naming the injected line, or
with ``path:`` and ``e.line is None`` for files that have no meaningful line (empty,
whitespace only, comments only, NUL bytes = binary). Invalid UTF-8 names the line of the
first bad byte. Messages stay short even for a 1 MB line.
"""
import collections
import random
import time

import pytest

from p2p_nav_core.geo.waypoints import WaypointError, load_waypoints

SEED = 7
N_FILES = 1200
MAX_MESSAGE_CHARS = 400
# comment characters Python's str.splitlines() treats as line breaks, but a file's line
# number (as an editor shows it, and as the loader must report it) does not
EXOTIC_BREAKS = ['\x0b', '\x0c', '\x1c', '\x1d', '\x1e', '\x85', '\u2028', '\u2029']


@pytest.fixture(scope='module')
def track_lines(field_data):
    lines = (field_data / 'tracks' / 'track_18mm_line.csv').read_text().split()
    assert len(lines) == 952 and all(',' in x for x in lines)
    return [tuple(x.split(',')) for x in lines]


def _fault(kind, rng, lat, lon, sep):
    """The text of the faulty line (str, or bytes for encoding faults) and the words the
    reason must contain."""
    if kind == 'nan':
        bad = rng.choice(['nan', 'NaN', 'inf', '-inf', 'Infinity', '1e999'])
        return (f'{bad}{sep}{lon}' if rng.random() < 0.5 else f'{lat}{sep}{bad}'), 'finite'
    if kind == 'lat_range':
        bad = rng.choice(['90.0000001', '-90.5', '91', '123.4', '-1e3', '950.98'])
        return f'{bad}{sep}{lon}', 'latitude'
    if kind == 'lon_range':
        bad = rng.choice(['180.0000001', '-180.5', '181', '360', '1e4', '-377.79'])
        return f'{lat}{sep}{bad}', 'longitude'
    if kind == 'missing_column':
        return rng.choice([lat, lon, f'{lat}{sep}', f'{sep}{lon}']), 'columns'
    if kind == 'extra_column':
        extra = rng.choice(['abc', 'N', '12m', 'x1', '12.5', '3.7779', '""'])
        return f'{lat}{sep}{lon}{sep}{extra}', 'columns'
    if kind == 'glued':
        return f'{lat}-{lon}', 'glued'
    if kind == 'zero':
        return rng.choice(['0 0', '0.0,0.0', '-0.0\t0', '0,-0.000', '+0 0e5']), '(0, 0)'
    if kind == 'token':
        bad = rng.choice(['abc', '50.98N', '0x1F', '5_0.98', '1.2.3', '--3.7', '3,7.7',
                          '\u0665\u0660.\u0669\u0668', '\uff15\uff10.98', 'e5', '.', '+-1'])
        return (f'{bad}{sep}{lon}' if rng.random() < 0.5 else f'{lat}{sep}{bad}'), ''
    if kind == 'gap':
        # 0.001 deg of latitude = 111 m > 50 m from the previous (real) point
        return f'{float(lat) + rng.choice([1e-3, -1e-3, 5e-2]):.10f}{sep}{lon}', 'allowed'
    if kind == 'utf8':
        bad = rng.choice([b'\xff', b'\xc3(', b'\xed\xa0\x80', b'\xe9', b'\x80\x80'])
        text = f'{lat}{sep}{lon}'.encode()
        i = rng.randrange(len(text) + 1)
        return text[:i] + bad + text[i:], 'UTF-8'
    if kind == 'nul':
        text = f'{lat}{sep}{lon}'
        i = rng.randrange(len(text) + 1)
        return text[:i] + '\x00' + text[i:], 'binary'
    if kind == 'huge_line':
        n = 1 << 20
        return rng.choice([lambda: '5' * n, lambda: f'{lat}{sep}' + '3' * n,
                           lambda: (f'{lat}{sep}{lon}{sep}' * (n // 24))[:n]])(), ''
    raise AssertionError(kind)


LINE_FAULTS = ['nan', 'lat_range', 'lon_range', 'missing_column', 'extra_column', 'glued',
               'zero', 'token', 'gap', 'utf8', 'nul']
WHOLE_FILE_FAULTS = ['empty', 'whitespace', 'comments_only', 'binary', 'single_point']


def _make(rng, track_lines, kind):
    """(bytes of the file, expected line or None, words of the reason)."""
    if kind == 'empty':
        return b'', None, 'empty'
    if kind == 'whitespace':
        return rng.choice([b' ', b'\n\n', b' \t\r\n  \r\n', b'\t', b'\xef\xbb\xbf\r\n']), \
            None, 'empty'
    if kind == 'binary':
        head = rng.choice([b'\x89PNG\r\n\x1a\n\x00\x00\x00\rIHDR', b'\x7fELF\x02\x01\x01\x00',
                           b'\x1f\x8b\x08\x00', b'PK\x03\x04\x14\x00\x00\x00'])
        body = bytes(rng.randrange(256) for _ in range(rng.randint(0, 2000)))
        return head + body, None, 'binary'
    sep = rng.choice([',', ' ', '\t', ', ', '  ', ';'])
    eol = rng.choice(['\n', '\r\n'])
    start = rng.randrange(len(track_lines) - 300)
    points = track_lines[start:start + rng.randint(2, 300)]
    if kind == 'single_point':
        points = points[:1]
    elif kind == 'huge_line':
        points = points[:50]
    # physical lines of the file: comments, blank lines, data; remember the data lines
    out = []
    if rng.random() < 0.3:
        out.append(rng.choice(['# track 18 mm', '# lat lon', '']))
    data_rows = []
    for lat, lon in points:
        r = rng.random()
        if r < 0.03:
            out.append('')
        elif r < 0.06:
            out.append('# note' + rng.choice(EXOTIC_BREAKS) + 'continued')
        data_rows.append(len(out))
        out.append(f'{lat}{sep}{lon}' + (f'  # p{len(data_rows)}' if rng.random() < 0.02
                                         else ''))
    if kind == 'comments_only':
        out = [x if x.startswith('#') or not x else '# ' + x for x in out]
        expected, words = None, 'empty'
    elif kind == 'single_point':
        expected, words = data_rows[0] + 1, 'only one'
    else:
        # a gap needs a previous point; the others may hit the first data line too
        k = rng.choice(data_rows[1:] if kind == 'gap' else data_rows)
        lat, lon = points[data_rows.index(k)]
        out[k], words = _fault(kind, rng, lat, lon, sep)
        expected = None if kind == 'nul' else k + 1
    bom = b'\xef\xbb\xbf' if rng.random() < 0.25 else b''
    parts = [x if isinstance(x, bytes) else x.encode('utf-8') for x in out]
    data = bom + eol.encode().join(parts) + (eol.encode() if rng.random() < 0.8 else b'')
    return data, expected, words


def _check(path, expected_line, words):
    """None if the file is refused as it must be, else what is wrong."""
    try:
        track = load_waypoints(path)
    except WaypointError as e:
        msg = str(e)
        where = f'{path}:{expected_line}: ' if expected_line is not None else f'{path}: '
        if e.line != expected_line:
            return f'line {e.line}, expected {expected_line}: {msg[:200]}'
        if not msg.startswith(where):
            return f'message does not start with {where!r}: {msg[:200]}'
        if words not in e.reason:
            return f'reason lacks {words!r}: {msg[:200]}'
        if len(msg) > len(str(path)) + MAX_MESSAGE_CHARS:
            return f'message of {len(msg)} characters'
        return None
    except Exception as e:  # noqa: BLE001 - any other exception is the failure counted
        return f'crash {type(e).__name__}: {e!s:.200}'
    return f'loaded {len(track)} points instead of refusing'


def test_generated_bad_files_are_refused_with_file_and_line(tmp_path, track_lines):
    rng = random.Random(SEED)
    kinds = LINE_FAULTS + WHOLE_FILE_FAULTS
    counts = collections.Counter()
    failures = []
    t0 = time.perf_counter()
    for i in range(N_FILES):
        # every kind equally often, plus a few 1 MB lines (slow to write, so fewer)
        kind = 'huge_line' if i % 100 == 99 else kinds[i % len(kinds)]
        data, line, words = _make(rng, track_lines, kind)
        path = tmp_path / f'bad_{i:04d}_{kind}.waypoint'
        path.write_bytes(data)
        counts[kind] += 1
        problem = _check(path, line, words)
        if problem:
            failures.append(f'{path.name}: {problem}')
    elapsed = time.perf_counter() - t0
    report = (f'{N_FILES} files in {elapsed:.1f} s: ' +
              ', '.join(f'{k} {v}' for k, v in sorted(counts.items())))
    print('\n' + report)
    assert sum(counts.values()) >= 1000
    assert not failures, f'{len(failures)} files not refused properly:\n' + \
        '\n'.join(failures[:15]) + '\n' + report


def _clean(track_lines, n, sep=',', eol='\n', bom=b''):
    rows = (track_lines + track_lines[::-1]) * (n // (2 * len(track_lines)) + 1)
    return bom + ''.join(f'{a}{sep}{b}{eol}' for a, b in rows[:n]).encode()


@pytest.mark.parametrize('bom, eol', [(b'', '\n'), (b'\xef\xbb\xbf', '\n'), (b'', '\r\n'),
                                      (b'\xef\xbb\xbf', '\r\n')])
def test_clean_bom_and_crlf_files_load(tmp_path, track_lines, bom, eol):
    path = tmp_path / 'clean.waypoint'
    path.write_bytes(_clean(track_lines, 952, eol=eol, bom=bom))
    track = load_waypoints(path)
    assert len(track) == 952
    assert track.first == (50.9824501559, 3.7779337071)
    assert track.line_numbers[-1] == 952


@pytest.mark.parametrize('bom, eol', [(b'\xef\xbb\xbf', '\n'), (b'', '\r\n'),
                                      (b'\xef\xbb\xbf', '\r\n')])
def test_bom_and_crlf_file_with_a_fault_names_the_line(tmp_path, track_lines, bom, eol):
    lines = _clean(track_lines, 100, eol=eol, bom=bom).split(eol.encode())
    lines[41] = b'50.98245-3.77793'                      # physical line 42
    path = tmp_path / 'faulty.waypoint'
    path.write_bytes(eol.encode().join(lines))
    with pytest.raises(WaypointError) as e:
        load_waypoints(path)
    assert e.value.line == 42 and str(e.value).startswith(f'{path}:42: ')


def test_huge_good_file_loads_and_huge_bad_file_names_its_line(tmp_path, track_lines):
    # 200,000 real points, back and forth along the track (neighbours a few mm apart)
    good = tmp_path / 'huge.csv'
    good.write_bytes(_clean(track_lines, 200_000))
    t0 = time.perf_counter()
    track = load_waypoints(good)
    elapsed = time.perf_counter() - t0
    print(f'\n200000-point file ({good.stat().st_size} bytes) loaded in {elapsed:.2f} s')
    assert len(track) == 200_000 and track.line_numbers[-1] == 200_000
    lines = good.read_bytes().split(b'\n')
    lines[199_990] = b'50.9824501559,nan'
    bad = tmp_path / 'huge_bad.csv'
    bad.write_bytes(b'\n'.join(lines))
    with pytest.raises(WaypointError) as e:
        load_waypoints(bad)
    assert e.value.line == 199_991


@pytest.mark.parametrize('token', ['5_0.9824501559', '\uff15\uff10.9824501559',
                                   '\u0665\u0660.9824501559'])
def test_underscore_and_non_ascii_digits_are_refused_on_the_first_line(tmp_path, token):
    # float() reads all three as 50.98245...; on the first line no gap check catches it
    path = tmp_path / 'digits.waypoint'
    path.write_text(f'{token},3.7779337071\n50.9824502832,3.7779335528\n', encoding='utf-8')
    with pytest.raises(WaypointError) as e:
        load_waypoints(path)
    assert e.value.line == 1 and 'not a decimal number' in e.value.reason


@pytest.mark.parametrize('brk', EXOTIC_BREAKS)
def test_exotic_break_in_a_comment_is_not_a_line_end(tmp_path, brk):
    # str.splitlines() breaks at these: 'continued' became a data line, numbers shifted
    path = tmp_path / 'comment.waypoint'
    path.write_text(f'# note{brk}continued\n50.9824501559 3.7779337071\n'
                    f'50.9824502832 3.7779335528\n', encoding='utf-8')
    assert load_waypoints(path).line_numbers == (2, 3)
