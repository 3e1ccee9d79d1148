"""Readers and writers of the Swumsuit input files in the formats of the thesis' Appendix C.

Files (Appendix C, Tables C-1, C-3, C-4, C-5):

- ``body_geometry.dat`` (Table C-1): 21 rows ``root_depth root_width tip_depth tip_width length density`` (lengths
  normalised by stature, the depth/width values are SEMI-axes, density relative to water), then 9 scalars (rows 22-30).
- ``joint_motion.dat`` (Table C-3): frames per cycle, then blocks ``body_id axis_code`` + one angle (deg) per frame,
  ended by ``0 0``.
- ``analysis_settings.dat`` (Table C-4): ``name=`` on one line, its value(s) on the following line(s).
- ``input_vg{x,y,z}.dat`` (m/s, absolute frame) and ``input_ome{1,2,3}.dat`` (deg/s, SWUM body frame) (Table C-5):
  one value per frame.

Numbers are written with Python's shortest exact float representation, so reading a file and writing it back gives the
same numbers (not necessarily the same bytes: Swumsuit's own files use Fortran-style ``0.``).

What is NOT known and therefore never written from our own knowledge: the meaning of the settings ``drag_gli``,
``divr``, ``direcd``, ``flagoutr``, ``flagoutf``, ``flagoutj``, ``flagouta`` and the convention of ``inidirec``.
:func:`write_swumsuit_inputs` copies them from a template (by default the official standard-crawl example shipped in
``data/swumsuit_standard_crawl``) and writes ``README_swimlib.txt`` beside the files saying so (Appendix C shows no
comment syntax for these files). The layouts of Swumsuit's OUTPUT files are not known either (only their content, thesis
Section 6.2.3); see :mod:`swimlib.swum.convert` for the reconversion, which works on arrays.

Example
-------
>>> from swimlib.swum import swumsuit
>>> geom = swumsuit.read_body_geometry(swumsuit.STANDARD_CRAWL_DIR / "body_geometry.dat")
>>> geom.height_m, geom.segments.shape
(1.705, (21, 6))
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from swimlib.errors import ModelError, TrialError
from swimlib.paths import DATA_DIR

STANDARD_CRAWL_DIR = DATA_DIR / "swumsuit_standard_crawl"

#: SWUM segment names in file order (thesis Fig. 6-2), ids 1..21.
SEGMENT_NAMES = (
    "lower_waist", "upper_waist", "lower_breast", "upper_breast", "shoulder", "neck", "head", "upper_hip",
    "lower_hip", "right_thigh", "left_thigh", "right_shank", "left_shank", "right_foot", "left_foot",
    "right_upper_arm", "left_upper_arm", "right_forearm", "left_forearm", "right_hand", "left_hand",
)
N_SEGMENTS = 21
GEOMETRY_COLUMNS = ("root_depth", "root_width", "tip_depth", "tip_width", "length", "density")
#: Table C-1 rows 22-30, in order (rows 22-27 normalised by stature; 28 in rad; 29 in m; 30 in kg).
GEOMETRY_SCALARS = (
    "shoulder_to_arm_root_y", "shoulder_to_arm_root_z", "neck_tip_to_head_root_x", "hip_tip_to_hip_joint_y",
    "hip_tip_to_hip_joint_z", "shank_tip_to_foot_joint_z", "hip_parts_angle_rad", "height_m", "weight_kg",
)
#: Appendix C axis codes of joint_motion.dat.
AXIS_CODES = {1: "x_b", 2: "y_b", 3: "z_b", 4: "x_b right shoulder elevation", 5: "y_b right shoulder elevation",
              6: "z_b right shoulder elevation", 7: "x_b left shoulder elevation", 8: "y_b left shoulder elevation",
              9: "z_b left shoulder elevation"}
#: Settings whose meaning is not documented (thesis, Appendix C, official example): always taken from a template.
UNDOCUMENTED_SETTINGS = ("drag_gli", "divr", "direcd", "flagoutr", "flagoutf", "flagoutj", "flagouta", "inidirec")
VELOCITY_FILES = ("input_vgx.dat", "input_vgy.dat", "input_vgz.dat")
ANGULAR_VELOCITY_FILES = ("input_ome1.dat", "input_ome2.dat", "input_ome3.dat")


def _num(x) -> str:
    """Shortest exact text of a number (ints stay ints)."""
    if isinstance(x, (int, np.integer)):
        return str(int(x))
    return _nums([x])[0]


def _nums(values) -> list:
    """`_num` of every value of a float array, checked and converted at once (a joint_motion.dat holds ~17,000)."""
    values = np.asarray(values, dtype=float)
    if not np.isfinite(values).all():
        raise ModelError(f"Swumsuit files take finite numbers only, got {float(values[~np.isfinite(values)][0])!r}.")
    return [repr(v) for v in values.tolist()]


def _parse_float(token: str, path, line_no: int, what: str) -> float:
    try:
        value = float(token.replace("D", "E").replace("d", "e"))
    except ValueError:
        raise TrialError(f"{path}, line {line_no}: expected {what} (a number), found {token!r}.") from None
    if not np.isfinite(value):
        raise TrialError(f"{path}, line {line_no}: {what} is not finite ({token!r}).")
    return value


def _parse_int(token: str, path, line_no: int, what: str) -> int:
    try:
        return int(token)
    except ValueError:
        raise TrialError(f"{path}, line {line_no}: expected {what} (an integer), found {token!r}.") from None


def _read_lines(path) -> list:
    path = Path(path)
    if not path.is_file():
        raise TrialError(f"Swumsuit file {path} does not exist.")
    return path.read_text().splitlines()


# ----------------------------------------------------------------------------------------------------------------------
# body_geometry.dat
# ----------------------------------------------------------------------------------------------------------------------
@dataclass
class BodyGeometry:
    """Contents of body_geometry.dat (Table C-1).

    Attributes
    ----------
    segments : (21, 6) array
        ``root_depth, root_width, tip_depth, tip_width, length`` normalised by stature (depth/width are SEMI-axes,
        depth along x_b, width along y_b) and ``density`` relative to water, segments in :data:`SEGMENT_NAMES` order.
    scalars : dict
        Rows 22-30 by the names of :data:`GEOMETRY_SCALARS`.
    """

    segments: np.ndarray
    scalars: dict = field(default_factory=dict)

    def __post_init__(self):
        self.segments = np.asarray(self.segments, dtype=float)
        if self.segments.shape != (N_SEGMENTS, 6):
            raise ModelError(f"body geometry needs a (21, 6) segment table, got shape {self.segments.shape}.")
        missing = [k for k in GEOMETRY_SCALARS if k not in self.scalars]
        if missing:
            raise ModelError(f"body geometry misses the scalars {missing} (Table C-1 rows 22-30).")
        if not np.all(np.isfinite(self.segments)) or np.any(self.segments[:, :5] <= 0) \
                or np.any(self.segments[:, 5] <= 0):
            bad = np.argwhere(~(self.segments > 0))
            raise ModelError(f"body geometry: semi-axes, lengths and densities must be positive and finite; bad "
                             f"entries (segment id, column) {[(int(i) + 1, GEOMETRY_COLUMNS[j]) for i, j in bad]}.")
        if self.height_m <= 0 or self.weight_kg <= 0:
            raise ModelError(f"body geometry: height {self.height_m} m and weight {self.weight_kg} kg must be > 0.")

    @property
    def height_m(self) -> float:
        return float(self.scalars["height_m"])

    @property
    def weight_kg(self) -> float:
        return float(self.scalars["weight_kg"])

    def segments_m(self) -> np.ndarray:
        """(21, 5) root depth, root width, tip depth, tip width, length in metres (semi-axes)."""
        return self.segments[:, :5] * self.height_m

    def volumes_m3(self) -> np.ndarray:
        """(21,) exact elliptic-frustum volume of each cone: pi L/6 (2 a0 b0 + a0 b1 + a1 b0 + 2 a1 b1)."""
        a0, b0, a1, b1, length = self.segments_m().T
        return np.pi * length / 6.0 * (2 * a0 * b0 + a0 * b1 + a1 * b0 + 2 * a1 * b1)

    def masses_kg(self, rho_water: float = 1000.0) -> np.ndarray:
        """(21,) mass of each cone from its exact volume and relative density."""
        return self.volumes_m3() * self.segments[:, 5] * rho_water


def read_body_geometry(path) -> BodyGeometry:
    """Read body_geometry.dat (Table C-1): 21 rows of 6 numbers, then 9 single numbers.

    Raises
    ------
    TrialError
        naming the file and line when a row has the wrong count of numbers or a non-number.
    """
    lines = [(i + 1, ln.split()) for i, ln in enumerate(_read_lines(path))]
    lines = [(i, t) for i, t in lines if t]
    if len(lines) < N_SEGMENTS + len(GEOMETRY_SCALARS):
        raise TrialError(f"{path}: body_geometry.dat needs 21 rows of 6 numbers and 9 single numbers "
                         f"(Appendix C, Table C-1); found only {len(lines)} non-empty lines.")
    rows = []
    for i, tokens in lines[:N_SEGMENTS]:
        if len(tokens) != 6:
            raise TrialError(f"{path}, line {i}: expected 6 numbers ({' '.join(GEOMETRY_COLUMNS)}) of segment "
                             f"{len(rows) + 1}, found {len(tokens)}.")
        rows.append([_parse_float(t, path, i, GEOMETRY_COLUMNS[j]) for j, t in enumerate(tokens)])
    scalars = {}
    for (i, tokens), name in zip(lines[N_SEGMENTS:N_SEGMENTS + 9], GEOMETRY_SCALARS):
        if len(tokens) != 1:
            raise TrialError(f"{path}, line {i}: expected one number ({name}), found {len(tokens)}.")
        scalars[name] = _parse_float(tokens[0], path, i, name)
    extra = lines[N_SEGMENTS + 9:]
    if extra:
        raise TrialError(f"{path}, line {extra[0][0]}: unexpected content after the 30 rows of Table C-1.")
    try:
        return BodyGeometry(np.array(rows), scalars)
    except ModelError as err:
        raise TrialError(f"{path}: {err}") from None


def write_body_geometry(path, geometry: BodyGeometry) -> Path:
    """Write body_geometry.dat in the Table C-1 layout."""
    path = Path(path)
    out = [" " + "  ".join(_num(v) for v in row) for row in geometry.segments]
    out += [_num(geometry.scalars[k]) for k in GEOMETRY_SCALARS]
    path.write_text("\n".join(out) + "\n")
    return path


# ----------------------------------------------------------------------------------------------------------------------
# joint_motion.dat
# ----------------------------------------------------------------------------------------------------------------------
@dataclass
class JointMotion:
    """Contents of joint_motion.dat (Table C-3): rotations applied in file order.

    Attributes
    ----------
    body_ids : (m,) int array, 1..21
    axis_codes : (m,) int array, 1..9 (:data:`AXIS_CODES`)
    angles_deg : (m, n_frames) array, degrees, one cycle
    """

    body_ids: np.ndarray
    axis_codes: np.ndarray
    angles_deg: np.ndarray

    def __post_init__(self):
        self.body_ids = np.asarray(self.body_ids, dtype=int).reshape(-1)
        self.axis_codes = np.asarray(self.axis_codes, dtype=int).reshape(-1)
        self.angles_deg = np.asarray(self.angles_deg, dtype=float).reshape(len(self.body_ids), -1)
        if len(self.axis_codes) != len(self.body_ids):
            raise ModelError("joint motion: body_ids and axis_codes differ in length.")
        bad = [(int(b), int(a)) for b, a in zip(self.body_ids, self.axis_codes)
               if not (1 <= b <= N_SEGMENTS and 1 <= a <= 9)]
        if bad:
            raise ModelError(f"joint motion: (body id, axis code) pairs {bad} are outside 1..21 / 1..9 (Appendix C).")
        if not np.all(np.isfinite(self.angles_deg)):
            raise ModelError("joint motion: angles must be finite.")

    @property
    def n_frames(self) -> int:
        return self.angles_deg.shape[1]

    def __len__(self):
        return len(self.body_ids)


def read_joint_motion(path) -> JointMotion:
    """Read joint_motion.dat (Table C-3); the file ends with the line ``0 0`` (or ``0``).

    Raises
    ------
    TrialError
        naming file and line for a bad header, a missing angle, a bad body/axis pair or a missing end marker.
    """
    raw = _read_lines(path)
    lines = [(i + 1, ln.split()) for i, ln in enumerate(raw) if ln.split()]
    if not lines:
        raise TrialError(f"{path}: empty joint_motion.dat (Appendix C, Table C-3).")
    i0, tok = lines[0]
    if len(tok) != 1:
        raise TrialError(f"{path}, line {i0}: expected the number of frames per cycle alone, found {tok}.")
    n = _parse_int(tok[0], path, i0, "number of frames per cycle")
    if n < 2:
        raise TrialError(f"{path}, line {i0}: the number of frames per cycle must be >= 2, found {n}.")
    ids, codes, angles = [], [], []
    k = 1
    while True:
        if k >= len(lines):
            raise TrialError(f"{path}: the file ends without the closing '0 0' line (Table C-3) after "
                             f"{len(ids)} rotation blocks.")
        i, tok = lines[k]
        if tok[0] == "0" and all(t == "0" for t in tok) and len(tok) <= 2:
            break
        if len(tok) != 2:
            raise TrialError(f"{path}, line {i}: expected 'body_id axis_code' of rotation block {len(ids) + 1}, "
                             f"found {raw[i - 1]!r}.")
        b = _parse_int(tok[0], path, i, "body id")
        a = _parse_int(tok[1], path, i, "axis code")
        if not (1 <= b <= N_SEGMENTS):
            raise TrialError(f"{path}, line {i}: body id {b} is outside 1..21.")
        if not (1 <= a <= 9):
            raise TrialError(f"{path}, line {i}: axis code {a} is outside 1..9 (Appendix C).")
        block = lines[k + 1:k + 1 + n]
        values = []
        for j, (ii, tt) in enumerate(block):
            if len(tt) != 1:
                raise TrialError(f"{path}, line {ii}: expected one angle (frame {j + 1} of {n} of body {b} axis "
                                 f"{a}), found {raw[ii - 1]!r}.")
            values.append(_parse_float(tt[0], path, ii, f"angle of frame {j + 1}"))
        if len(values) < n:
            raise TrialError(f"{path}: rotation block of body {b} axis {a} (line {i}) has {len(values)} angles, "
                             f"expected {n}.")
        ids.append(b)
        codes.append(a)
        angles.append(values)
        k += 1 + n
    if k + 1 < len(lines):
        raise TrialError(f"{path}, line {lines[k + 1][0]}: unexpected content after the closing '0 0'.")
    return JointMotion(np.array(ids, int), np.array(codes, int), np.array(angles, float).reshape(len(ids), n))


def write_joint_motion(path, motion: JointMotion) -> Path:
    """Write joint_motion.dat in the Table C-3 layout (angles in degrees, closing ``0 0``)."""
    path = Path(path)
    out = [f" {motion.n_frames}"]
    for b, a, values in zip(motion.body_ids, motion.axis_codes, motion.angles_deg):
        out.append(f" {int(b)} {int(a)}")
        out += ["  " + text for text in _nums(values)]
    out.append("0 0")
    path.write_text("\n".join(out) + "\n")
    return path


# ----------------------------------------------------------------------------------------------------------------------
# analysis_settings.dat
# ----------------------------------------------------------------------------------------------------------------------
def read_analysis_settings(path) -> dict:
    """Read analysis_settings.dat (Table C-4) into an ordered ``{name: value}`` dict.

    A value is an int, a float, or for several numbers a list of rows (lists of numbers), as in the file
    (e.g. ``inidirec`` -> 3 rows of 3).
    """
    settings = {}
    name = None
    for i, line in enumerate(_read_lines(path), start=1):
        text = line.strip()
        if not text:
            continue
        if "=" in text:
            key, _, rest = text.partition("=")
            key = key.strip()
            if not key or rest.strip():
                raise TrialError(f"{path}, line {i}: expected 'name=' alone on its line (Table C-4), found "
                                 f"{line!r}.")
            if key in settings:
                raise TrialError(f"{path}, line {i}: setting {key!r} appears twice.")
            name = key
            settings[name] = []
            continue
        if name is None:
            raise TrialError(f"{path}, line {i}: a value {line!r} before any 'name=' line.")
        row = []
        for tok in text.split():
            if _is_int(tok):
                row.append(int(tok))
            else:
                row.append(_parse_float(tok, path, i, f"value of {name}"))
        settings[name].append(row)
    if not settings:
        raise TrialError(f"{path}: no 'name=' lines found (Table C-4).")
    out = {}
    for key, rows in settings.items():
        if not rows:
            raise TrialError(f"{path}: setting {key!r} has no value.")
        out[key] = rows[0][0] if len(rows) == 1 and len(rows[0]) == 1 else rows
    return out


def _is_int(tok: str) -> bool:
    t = tok[1:] if tok[:1] in "+-" else tok
    return t.isdigit()


def write_analysis_settings(path, settings: dict) -> Path:
    """Write analysis_settings.dat: ``name=`` then the value(s), one row per line, blank line between settings."""
    path = Path(path)
    out = []
    for key, value in settings.items():
        out.append(f"{key}=")
        rows = value if isinstance(value, (list, tuple, np.ndarray)) else [[value]]
        rows = [r if isinstance(r, (list, tuple, np.ndarray)) else [r] for r in rows]
        for r in rows:
            out.append(" " + "  ".join(_num(v) for v in r))
        out.append("")
    path.write_text("\n".join(out) + "\n")
    return path


# ----------------------------------------------------------------------------------------------------------------------
# input_vg*.dat, input_ome*.dat
# ----------------------------------------------------------------------------------------------------------------------
def read_series(path) -> np.ndarray:
    """Read one input_vg*/input_ome* file (Table C-5): one number per line -> (n,) array."""
    values = []
    for i, line in enumerate(_read_lines(path), start=1):
        tok = line.split()
        if not tok:
            continue
        if len(tok) != 1:
            raise TrialError(f"{path}, line {i}: expected one number per line (Table C-5), found {line!r}.")
        values.append(_parse_float(tok[0], path, i, "velocity"))
    if not values:
        raise TrialError(f"{path}: no values (Table C-5).")
    return np.array(values)


def write_series(path, values) -> Path:
    path = Path(path)
    values = np.asarray(values, dtype=float).reshape(-1)
    path.write_text("\n".join(" " + text for text in _nums(values)) + "\n")
    return path


def read_whole_body_velocities(folder) -> tuple:
    """Read the six velocity files -> ``(vg (n, 3) m/s absolute frame, ome (n, 3) deg/s SWUM body frame)``."""
    folder = Path(folder)
    vg = np.stack([read_series(folder / f) for f in VELOCITY_FILES], axis=1)
    ome = np.stack([read_series(folder / f) for f in ANGULAR_VELOCITY_FILES], axis=1)
    return vg, ome


# ----------------------------------------------------------------------------------------------------------------------
# a whole input folder
# ----------------------------------------------------------------------------------------------------------------------
def write_swumsuit_inputs(folder, geometry: BodyGeometry, motion: JointMotion, vg_mps=None, ome_degps=None,
                          settings: dict | None = None, template_dir=STANDARD_CRAWL_DIR) -> dict:
    """Write a Swumsuit input folder (the nine Appendix C files) and README_swimlib.txt.

    Parameters
    ----------
    folder : path, created if missing
    geometry, motion : the body_geometry.dat / joint_motion.dat contents
    vg_mps : (n, 3) whole-body COM velocity in the absolute frame, m/s (input_vg{x,y,z}.dat), optional
    ome_degps : (n, 3) whole-body angular velocity in the SWUM body frame, deg/s (input_ome{1,2,3}.dat), optional
    settings : documented settings to set (cycle, time_step, cycle_num, cn, ct, ca, divl, divt, inipos, inivel,
        iniavel). Undocumented ones (:data:`UNDOCUMENTED_SETTINGS`) are refused here and always copied from the
        template's analysis_settings.dat.
    template_dir : folder whose analysis_settings.dat supplies every setting not given (default: official example)

    Returns
    -------
    dict name -> written path
    """
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    template = read_analysis_settings(Path(template_dir) / "analysis_settings.dat")
    settings = dict(settings or {})
    refused = [k for k in settings if k in UNDOCUMENTED_SETTINGS]
    if refused:
        raise ModelError(f"settings {refused} have no documented meaning (thesis Appendix C, official example); they "
                         f"are copied from the template {template_dir} and cannot be set here.")
    merged = dict(template)
    merged.update(settings)
    written = {
        "body_geometry": write_body_geometry(folder / "body_geometry.dat", geometry),
        "joint_motion": write_joint_motion(folder / "joint_motion.dat", motion),
        "analysis_settings": write_analysis_settings(folder / "analysis_settings.dat", merged),
    }
    for arr, names, what in ((vg_mps, VELOCITY_FILES, "vg"), (ome_degps, ANGULAR_VELOCITY_FILES, "ome")):
        if arr is None:
            continue
        arr = np.asarray(arr, dtype=float)
        if arr.ndim != 2 or arr.shape[1] != 3:
            raise ModelError(f"{what} must be shaped (n_frames, 3), got {arr.shape}.")
        for j, name in enumerate(names):
            written[name] = write_series(folder / name, arr[:, j])
    copied = [k for k in merged if k not in settings]
    lines = [
        "Swumsuit input files written by swimlib (swimlib.swum.swumsuit), formats of the thesis' Appendix C.",
        f"Settings copied unchanged from the template {Path(template_dir) / 'analysis_settings.dat'}:",
        "  " + ", ".join(copied),
        "Of these, the meaning of " + ", ".join(k for k in UNDOCUMENTED_SETTINGS if k in merged)
        + " is not documented (thesis, Appendix C, official example; for inidirec the matrix convention is not: the "
        "example's diag(-1, -1, 1) fits no prone start we could derive): they are template values, not ours.",
        "Set by swimlib: " + (", ".join(settings) if settings else "(none)"),
        "Angles in joint_motion.dat are in degrees, applied in file order as absolute rotations (Appendix C).",
        "input_vg*.dat: m/s in the absolute frame; input_ome*.dat: deg/s in the SWUM body frame (Table C-5).",
    ]
    readme = folder / "README_swimlib.txt"
    readme.write_text("\n".join(lines) + "\n")
    written["readme"] = readme
    return written


def read_standard_crawl() -> tuple:
    """The official example: ``(BodyGeometry, JointMotion, settings dict)``."""
    return (read_body_geometry(STANDARD_CRAWL_DIR / "body_geometry.dat"),
            read_joint_motion(STANDARD_CRAWL_DIR / "joint_motion.dat"),
            read_analysis_settings(STANDARD_CRAWL_DIR / "analysis_settings.dat"))
