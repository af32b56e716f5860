"""texforge: meshes and photos to textured assets, from Python (docs/python.md).

Meshes are :class:`Mesh` objects whose arrays are numpy views of the C++ storage. Every command
takes the CLI's options as keyword arguments, spelled as on the command line with ``_`` for
``-`` (``max_angle=30`` is ``--max-angle 30``; ``True`` is a flag, ``False``/``None`` leave it
out; a tuple gives several values, ``axis=(0, 0, 1)``). They are parsed by the CLI's own
definitions, so the names, defaults, ranges and error messages are those of ``texforge COMMAND
--help`` (:func:`help_text`). Long calls release the GIL; ``progress`` is a callable
``progress(stage: str, fraction: float)`` called from the working thread with the GIL held.
Errors are :class:`Error` with ``.file`` and ``.message``.
"""
from __future__ import annotations

import json as _json
import os as _os
import tempfile as _tempfile
import warnings as _warnings


class Error(Exception):
    """A texforge error: ``str(e)`` is the CLI's message, ``.file`` the file or option it names
    (may be empty), ``.message`` what is wrong."""

    def __init__(self, text, file="", message=None):
        super().__init__(text)
        self.file = file
        self.message = text if message is None else message

    def __reduce__(self):  # pickled whole (multiprocessing, Dask): file and message survive
        return type(self), (self.args[0], self.file, self.message)


class TexforgeWarning(UserWarning):
    """A recoverable problem a reader or writer reported (the CLI's ``texforge: warning:``)."""


from . import _texforge  # noqa: E402  (Error must exist first: the C++ side raises it)
from ._texforge import Mesh, __version__  # noqa: E402

__all__ = ["__version__", "Error", "TexforgeWarning", "Mesh", "mesh", "read_mesh", "write_mesh", "read_image", "info",
           "stats", "unwrap", "bake", "texture_from_photos", "capture", "render", "morph", "fuse",
           "weather_sample", "weather_apply", "run", "help_text", "read_manifest", "run_job", "finished_report", "batch_summary"]


def _text(value):
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, _os.PathLike):
        return _os.fspath(value)
    return str(value)


def _args(options):
    """Keyword options -> command-line arguments for the CLI's parser (no names are known here)."""
    out = []
    for key, value in options.items():
        if value is None or value is False:
            continue
        flag = ("-" if len(key) == 1 else "--") + key.replace("_", "-")
        if value is True:
            out.append(flag)
        elif isinstance(value, (tuple, list)):
            out.append(flag)
            out.extend(_text(v) for v in value)
        else:
            out += [flag, _text(value)]
    return out


def _warn(messages):
    for m in messages:
        _warnings.warn(m, TexforgeWarning, stacklevel=3)


def mesh(positions, triangles, *, uv=None, uv_index=None, normals=None, normal_index=None, colors=None,
         face_segment=None, segment_names=None):
    """A :class:`Mesh` from numpy arrays (copied once into the C++ storage; afterwards the Mesh's
    arrays are views). ``uv``/``normals`` with one row per vertex and no index use ``triangles``
    as their index. Raises :class:`Error` when the arrays do not make a valid mesh."""
    m = Mesh()
    m.positions = positions
    m.triangles = triangles
    for name, values, index in (("uv", uv, uv_index), ("normal", normals, normal_index)):
        if values is None:
            continue
        setattr(m, "uv" if name == "uv" else "normals", values)
        setattr(m, name + "_index", triangles if index is None else index)
    if colors is not None:
        m.colors = colors
    if face_segment is not None:
        m.face_segment = face_segment
        if segment_names is None:
            top = int(m.face_segment.max()) + 1 if len(m.face_segment) else 0
            segment_names = ["segment %d" % i for i in range(top)]
    if segment_names is not None:
        m.segment_names = list(segment_names)
    m.validate()
    return m


def _mesh_of(mesh_or_path):
    if isinstance(mesh_or_path, Mesh):
        return mesh_or_path
    return read_mesh(mesh_or_path)


def read_mesh(path):
    """Reads a mesh file (.obj .ply .off .stl .wrl .gltf .glb); reader warnings become
    :class:`TexforgeWarning`."""
    m, warnings = _texforge.read_mesh(_os.fspath(path))
    _warn(warnings)
    return m


def write_mesh(mesh, path, *, binary=True, embed_textures=True, web=False):
    """Writes a mesh atomically, by extension. ``binary``: PLY/STL binary; ``embed_textures``:
    .gltf data URIs; ``web``: the GLB through ``texforge optimize``'s web preset (as ``--web``)."""
    _warn(_texforge.write_mesh(mesh, _os.fspath(path), binary, embed_textures, web))


def read_image(path):
    """An image file as a (height, width, channels) numpy array (uint8, uint16 or float32; row 0
    is the top), owned by numpy without a copy of the decoded pixels."""
    return _texforge.read_image(_os.fspath(path))


def info(mesh_or_path):
    """The report of ``texforge info --json``: of a file (path), or of an in-memory Mesh
    (``file`` "" and ``format`` None, no ``faces_by_arity``)."""
    if isinstance(mesh_or_path, Mesh):
        return _json.loads(_texforge.info_mesh(mesh_or_path, ""))
    return _json.loads(_texforge.info_path(_os.fspath(mesh_or_path)))


def stats(mesh, **options):
    """The UV distortion report of ``texforge stats --json`` (options: ``resolution``)."""
    return _json.loads(_texforge.stats(_mesh_of(mesh), _args(options)))


def unwrap(mesh, *, progress=None, **options):
    """``texforge unwrap`` on a mesh in memory: returns ``(unwrapped copy, report)``; the input is
    not changed. The copy has ``uv``/``uv_index`` (charts are its UV seams; like the CLI's output it
    has no ``face_chart``). Options as the CLI's (e.g.
    ``method="abf"``, ``max_angle=45``, ``resolution=2048``, ``checker=True``, ``layout="uv.png"``);
    the report is ``--report``'s JSON (``distortion`` when ``report=`` or ``json=True`` asks for it)."""
    out, report = _texforge.unwrap(_mesh_of(mesh), _args(options), progress)
    return out, _json.loads(report)


def run(command, *args, progress=None, **options):
    """Runs ``texforge COMMAND ARGS... --OPTIONS`` in this process (GIL released; progress to the
    callback; nothing on stderr but warnings). Positional ``args`` come first, then the options.
    Returns the exit code; raises :class:`Error`."""
    return _texforge.run_command(command, ["-q"] + [_text(a) for a in args] + _args(options), progress)


def help_text(command):
    """``texforge COMMAND --help``: the options every function here accepts for that command."""
    return _texforge.command_help(command)


class _Workdir:
    """A temporary folder for files the CLI's commands read and write; in-memory meshes are
    written there as GLB (all attributes, textures embedded)."""

    def __enter__(self):
        self._dir = _tempfile.TemporaryDirectory(prefix="texforge-")
        self.path = self._dir.name
        return self

    def __exit__(self, *exc):
        self._dir.cleanup()

    def file(self, name):
        return _os.path.join(self.path, name)

    def mesh_path(self, mesh_or_path, name):
        if isinstance(mesh_or_path, Mesh):
            path = self.file(name + ".glb")
            write_mesh(mesh_or_path, path)
            return path
        return _os.fspath(mesh_or_path)


def _load_json(path):
    with open(path, encoding="utf-8") as f:
        return _json.load(f)


def bake(high, low, maps=None, *, output=None, progress=None, **options):
    """``texforge bake --high HIGH --low LOW``: returns ``(images, report)`` where images maps
    each baked map's name to a numpy array (as written: PNG 8/16-bit or EXR). ``maps``: a list or
    the CLI's comma-separated string. ``output``: also keep the files (a folder, or a .glb/.gltf/.obj
    with the maps attached; then the attached maps are not in ``images``)."""
    if isinstance(maps, (list, tuple)):
        maps = ",".join(maps)
    with _Workdir() as w:
        out = _os.fspath(output) if output is not None else w.file("maps")
        report_path = w.file("report.json")
        run("bake", high=w.mesh_path(high, "high"), low=w.mesh_path(low, "low"), output=out, maps=maps,
            report=report_path, progress=progress, **options)
        report = _load_json(report_path)
        images = {m["map"]: read_image(m["file"]) for m in report["maps"] if _os.path.splitext(m["file"])[1].lower()
                  in (".png", ".exr", ".tif", ".tiff", ".jpg")}
        if output is None:
            report["output"] = None
            for m in report["maps"]:
                m["file"] = None
        return images, report


def texture_from_photos(mesh, cameras, images=None, *, output=None, progress=None, **options):
    """``texforge texture MESH --cameras CAMERAS [--images DIR]``: returns ``(textured mesh,
    report)``; the texture is embedded in the returned Mesh (``output`` also keeps the file)."""
    with _Workdir() as w:
        out = _os.fspath(output) if output is not None else w.file("textured.glb")
        report_path = w.file("report.json")
        run("texture", w.mesh_path(mesh, "mesh"), cameras=cameras, images=images, output=out, report=report_path,
            progress=progress, **options)
        return read_mesh(out), _load_json(report_path)


def capture(cameras, images=None, *, output=None, progress=None, **options):
    """``texforge capture --cameras CAMERAS [--images DIR]``: photos -> textured model; returns
    ``(mesh, report)`` (``output``: also keep the .glb/.gltf)."""
    with _Workdir() as w:
        out = _os.fspath(output) if output is not None else w.file("capture.glb")
        report_path = w.file("report.json")
        run("capture", cameras=cameras, images=images, output=out, report=report_path, progress=progress, **options)
        return read_mesh(out), _load_json(report_path)


def render(mesh, *, output=None, progress=None, **options):
    """``texforge render MODEL``: returns ``(image, report)``: the image (or contact sheet with
    ``turntable=N``) as a (height, width, channels) uint8 array and the JSON report (views, pixels
    covered, seconds). Options as the CLI's: ``view="30,20"``, ``size="256x256"``,
    ``shading="lit"``, ``background="transparent"``..."""
    with _Workdir() as w:
        out = _os.fspath(output) if output is not None else w.file("render.png")
        report_path = w.file("report.json")
        run("render", w.mesh_path(mesh, "model"), output=out, report=report_path, progress=progress, **options)
        report = _load_json(report_path)
        if output is None:
            report["output"] = None
        return read_image(out), report


def morph(scan, *, output=None, progress=None, **options):
    """``texforge morph SCAN -o DIR``: scan -> light model whose colour shows the relief; returns
    ``(low mesh, report)`` (morph.json). ``output``: keep the whole folder there."""
    with _Workdir() as w:
        out = _os.fspath(output) if output is not None else w.file("morph")
        run("morph", w.mesh_path(scan, "scan"), output=out, progress=progress, **options)
        return read_mesh(_os.path.join(out, "low.glb")), _load_json(_os.path.join(out, "morph.json"))


def fuse(diffuse, relief_or_normal, *, output=None, progress=None, **options):
    """``texforge fuse DIFFUSE RELIEF_OR_NORMAL`` (image paths): returns ``(fused texture array,
    report)`` (charts, mode, mean CIEDE2000 from the diffuse, seconds)."""
    with _Workdir() as w:
        out = _os.fspath(output) if output is not None else w.file("fused.png")
        report_path = w.file("report.json")
        run("fuse", diffuse, relief_or_normal, output=out, report=report_path, progress=progress, **options)
        report = _load_json(report_path)
        if output is None:
            report["output"] = None
        return read_image(out), report


def weather_sample(photo, output, *, progress=None, **options):
    """``texforge weather sample PHOTO -o DIR``: a material sample folder; returns its report
    (DIR/sample.json)."""
    output = _os.fspath(output)
    run("weather", "sample", photo, output=output, progress=progress, **options)
    return _load_json(_os.path.join(output, "sample.json"))


def weather_apply(mesh, sample, *, output=None, progress=None, **options):
    """``texforge weather apply MESH --sample DIR``: returns ``(weathered mesh, report)``."""
    with _Workdir() as w:
        out = _os.fspath(output) if output is not None else w.file("weathered.glb")
        report_path = w.file("report.json")
        run("weather", "apply", w.mesh_path(mesh, "mesh"), sample=sample, output=out, report=report_path,
            progress=progress, **options)
        return read_mesh(out), _load_json(report_path)


# --- texforge batch's jobs (the runner texforge-dask's workers call; texforge/dask_batch.py) ---

def _job_text(job):
    return job if isinstance(job, str) else _json.dumps(job)


def read_manifest(path):
    """The jobs of a ``texforge batch`` manifest (JSON Lines), as dicts, parsed by the batch's own
    reader: a malformed line, an unknown command or a duplicate id is an :class:`Error` naming the
    manifest and line."""
    return [_json.loads(j) for j in _texforge.read_manifest(_os.fspath(path))]


def run_job(job, manifest_dir, out_dir, *, threads=1, force=False):
    """Runs one batch job (a dict or its JSON text) in this process, exactly as ``texforge batch``
    does: inputs relative to `manifest_dir`, outputs into OUT_DIR/<id>/ (written atomically),
    skipped when its recorded report has the same content hash (unless `force`). Returns the
    job's report (status ok / failed / skipped); a job's own failure is reported, not raised."""
    return _json.loads(_texforge.run_job(_job_text(job), _os.fspath(manifest_dir), _os.fspath(out_dir), threads, force))


def finished_report(job, manifest_dir, out_dir):
    """The recorded report (status "skipped") when OUT_DIR/<id>/ holds this job finished with the
    same content hash, else None: the rule :func:`run_job` skips by."""
    r = _texforge.finished_report(_job_text(job), _os.fspath(manifest_dir), _os.fspath(out_dir))
    return None if r is None else _json.loads(r)


def batch_summary(reports, wall_seconds, where):
    """``texforge batch``'s summary table of these job reports (a row per job, then the totals)."""
    return _texforge.batch_summary([_json.dumps(r) for r in reports], wall_seconds, where)
