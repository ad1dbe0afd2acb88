"""The package layout keeps the pipeline's one-way data flow (docs/design.md §1, style.md item 2)."""

import ast
import sys
from pathlib import Path

import flybyinv

PKG = Path(flybyinv.__file__).parent
ORDER = ["core", "body", "dynamics", "observe", "invert", "interior", "scenarios", "campaign",
         "studies", "report", "cli"]
"""Pipeline order: a stage may import only stages before it (and the shared top-level modules)."""
SHARED = {"errors", "_values", "_progress", "__init__", "_worker_env", "_toml_fields"}
CORE_ALLOWED = {"numpy", "numba", "math"} | set(sys.stdlib_module_names)


def _imports(path: Path):
    tree = ast.parse(path.read_text())
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                yield alias.name, 0
        elif isinstance(node, ast.ImportFrom):
            yield node.module or "", node.level


def _stage_of(path: Path) -> str:
    rel = path.relative_to(PKG).parts
    return rel[0].removesuffix(".py")


def _target_stage(path: Path, module: str, level: int) -> str | None:
    if level == 0:
        if not module.startswith("flybyinv"):
            return None
        parts = module.split(".")[1:]
    else:
        base = list(path.relative_to(PKG).parts[:-1])
        base = base[: len(base) - (level - 1)] if level > 1 else base
        parts = base + (module.split(".") if module else [])
    return parts[0] if parts else "__init__"


ARCHITECTURE = Path(__file__).resolve().parents[1] / "docs" / "architecture.md"


def _documented_packages() -> dict:
    """``{"invert/common": {"core", "body", ...}}``: the rows of docs/architecture.md's package
    table (first cell `` `name/` ``, last cell the flybyinv stages it may import)."""
    rows = {}
    for line in ARCHITECTURE.read_text().splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) < 3 or not (cells[0].startswith("`") and cells[0].endswith("/`")):
            continue
        name = cells[0].strip("`").rstrip("/")
        assert name not in rows, f"docs/architecture.md lists `{name}/` twice"
        rows[name] = {w.strip() for w in cells[-1].replace(" only", "").split(",")}
    return rows


def test_architecture_doc_lists_every_package():
    documented = set(_documented_packages())
    actual = {p.parent.relative_to(PKG).as_posix() for p in PKG.rglob("__init__.py")} - {"."}
    missing = sorted(documented - actual)
    unlisted = sorted(actual - documented)
    assert not missing, f"docs/architecture.md lists packages that are not in src/: {missing}"
    assert not unlisted, f"packages in src/ without a row in docs/architecture.md: {unlisted}"


def test_architecture_doc_names_what_each_package_imports():
    bad = []
    for name, allowed in _documented_packages().items():
        own = name.split("/")[0]
        for path in (PKG / name).glob("*.py"):
            for module, level in _imports(path):
                target = _target_stage(path, module, level)
                if target in (None, own) or target in SHARED or target not in ORDER:
                    continue
                if target not in allowed:
                    bad.append(f"{path.relative_to(PKG)} imports {target}")
    assert not bad, ("docs/architecture.md's imports column leaves out:\n" + "\n".join(bad))


def test_no_stage_reaches_back():
    bad = []
    for path in PKG.rglob("*.py"):
        stage = _stage_of(path)
        if stage in SHARED:
            continue
        for module, level in _imports(path):
            target = _target_stage(path, module, level)
            if target is None or target in SHARED or target == stage:
                continue
            if ORDER.index(target) > ORDER.index(stage):
                bad.append(f"{path.relative_to(PKG)} imports {target}")
    assert not bad, "later stages imported by earlier ones:\n" + "\n".join(bad)


def test_core_imports_only_numpy_numba_math_and_stdlib():
    bad = []
    for path in (PKG / "core").rglob("*.py"):
        for module, level in _imports(path):
            if level:
                target = _target_stage(path, module, level)
                if target != "core":
                    bad.append(f"{path.relative_to(PKG)} imports flybyinv.{target}")
            elif module.split(".")[0] not in CORE_ALLOWED:
                bad.append(f"{path.relative_to(PKG)} imports {module}")
    assert not bad, "\n".join(bad)


def _imported_stages(stage: str):
    for path in (PKG / stage).rglob("*.py"):
        for module, level in _imports(path):
            yield path.relative_to(PKG), _target_stage(path, module, level)


def test_studies_do_not_reach_into_core():
    """Issue 19 item 3: a study is built on the public functions of the stages (dynamics/,
    invert/, campaign/ ...), never on the numba kernels of core/."""
    bad = [f"{rel} imports core" for rel, target in _imported_stages("studies")
           if target == "core"]
    assert not bad, "\n".join(bad)


def test_campaign_machinery_does_not_import_studies():
    """Issue 19 item 3: campaign/ is the machinery; the one-off studies sit on top of it."""
    bad = [f"{rel} imports studies" for rel, target in _imported_stages("campaign")
           if target == "studies"]
    assert not bad, "\n".join(bad)


def test_modules_stay_small():
    # style.md item 5: one idea per module, <= ~400 lines (450 allowed for docstring-heavy ones)
    big = [f"{p.relative_to(PKG)}: {n}" for p in PKG.rglob("*.py")
           if (n := len(p.read_text().splitlines())) > 450]
    assert not big, big


def test_top_level_verbs_resolve():
    for name in flybyinv.__all__:
        assert getattr(flybyinv, name) is not None
    import pytest

    with pytest.raises(AttributeError, match="no attribute 'nonsense'"):
        flybyinv.nonsense  # noqa: B018


# --- import graph: no cycles anywhere, and the rooms of invert/ (style.md item 25) ------------

def _module_name(path: Path, root: Path) -> str:
    parts = list(path.relative_to(root.parent).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def import_graph(root: Path) -> dict[str, set[str]]:
    """``module -> modules it imports`` inside the package at ``root``, from the source (``ast``).

    Every import counts, also one inside a function (a late import does not make a cycle go away,
    it only hides it). ``from X import name`` is an edge to ``X.name`` when that is a module of
    the package, else to ``X``; parent packages are not edges (Python imports them first, a
    package importing its own submodules is not a cycle)."""
    files = {_module_name(p, root): p for p in root.rglob("*.py")}
    graph: dict[str, set[str]] = {}
    for name, path in files.items():
        is_pkg = path.name == "__init__.py"
        package = name if is_pkg else name.rpartition(".")[0]
        edges = set()
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                if node.level:
                    base = package.split(".")
                    base = base[: len(base) - (node.level - 1)]
                    mod = ".".join(base + ([node.module] if node.module else []))
                else:
                    mod = node.module or ""
                targets = [f"{mod}.{a.name}" if f"{mod}.{a.name}" in files else mod
                           for a in node.names]
            else:
                continue
            edges.update(t for t in targets if t in files and t != name)
        graph[name] = edges
    return graph


def find_cycle(graph: dict[str, set[str]]) -> list[str] | None:
    """One import cycle as ``[a, b, ..., a]``, or None (iterative depth-first search)."""
    state: dict[str, int] = {}  # 1 = on the current path, 2 = finished
    for start in sorted(graph):
        if state.get(start):
            continue
        path, stack = [start], [iter(sorted(graph[start]))]
        state[start] = 1
        while stack:
            nxt = next(stack[-1], None)
            if nxt is None:
                state[path.pop()] = 2
                stack.pop()
            elif state.get(nxt) == 1:
                return path[path.index(nxt):] + [nxt]
            elif not state.get(nxt):
                state[nxt] = 1
                path.append(nxt)
                stack.append(iter(sorted(graph.get(nxt, ()))))
    return None


def test_no_import_cycle_in_src():
    cycle = find_cycle(import_graph(PKG))
    assert cycle is None, "import cycle: " + " -> ".join(cycle)


def test_cycle_finder_finds_a_planted_cycle(tmp_path):
    # the check above can fail: a two-module cycle hidden in a function-level import is found
    pkg = tmp_path / "pkg"
    (pkg / "sub").mkdir(parents=True)
    (pkg / "__init__.py").write_text("from . import a\n")
    (pkg / "sub" / "__init__.py").write_text("")
    (pkg / "a.py").write_text("from .sub.b import f\n")
    (pkg / "sub" / "b.py").write_text("def f():\n    from ..a import g\n    return g\n")
    graph = import_graph(pkg)
    assert graph["pkg.sub.b"] == {"pkg.a"}
    cycle = find_cycle(graph)
    assert cycle is not None and set(cycle) == {"pkg.a", "pkg.sub.b"}
    (pkg / "sub" / "b.py").write_text("def f():\n    return 1\n")
    assert find_cycle(import_graph(pkg)) is None


INVERT_ROOMS = {
    "common": {"common"},
    "orbit": {"common"},
    "orbit_perturbed": {"common", "orbit"},
    "attitude": {"common", "orbit", "orbit_perturbed"},
    "inertia": {"common", "orbit", "attitude", "orbit_perturbed"},
    "offset": {"common", "orbit", "attitude", "orbit_perturbed"},
    "crb": {"common", "orbit", "orbit_perturbed", "attitude"},
    "registry": {"common", "orbit", "attitude", "inertia", "offset"},
    "frontend": {"common", "registry"},
    "__init__": {"common", "registry", "frontend", "inertia", "offset"},
    "shape_error": {"common"},
}
"""Room of invert/ -> the rooms it may import (its own always allowed). The Cramér–Rao bound is
built from the forward model (orbit, attitude), never from an estimator's internals."""
INVERT_EXCEPTIONS = {("invert.offset.batch", "inertia")}
"""The batch offset fit refits the orbit with the attitude from the batch inertia fit."""


def _invert_room(module: str) -> str:
    parts = module.split(".")[2:]  # flybyinv.invert.<room>...
    return parts[0] if parts else "__init__"


def test_invert_rooms_import_one_way():
    graph = import_graph(PKG)
    bad = []
    for mod, targets in graph.items():
        if not mod.startswith("flybyinv.invert"):
            continue
        room = _invert_room(mod)
        assert room in INVERT_ROOMS, f"{mod}: new room {room!r} of invert/ needs its arrows here"
        for t in targets:
            if not t.startswith("flybyinv.invert"):
                continue
            to = _invert_room(t)
            allowed = INVERT_ROOMS[room] | {room}
            if to not in allowed and (mod.removeprefix("flybyinv."), to) not in INVERT_EXCEPTIONS:
                bad.append(f"{mod} imports {t} ({room} -> {to} is not an allowed arrow)")
    assert not bad, "\n".join(bad)


def _engine_stages():
    """Every registered engine with its options class, and the inner stages that carry the
    options object on (the batch fit's strategy and set-up, the fixed-degree closed forms)."""
    from flybyinv.invert.inertia import batch, batch_fit, integral, linear
    from flybyinv.invert.offset import joint
    from flybyinv.invert.registry import COM_METHODS, INERTIA_METHODS, MEASURED_METHODS

    out = [(f"{family} {name}", spec.engine, spec.options)
           for family, reg in (("inertia", INERTIA_METHODS), ("com_offset", COM_METHODS),
                               ("measured", MEASURED_METHODS))
           for name, spec in reg.items()]
    out += [("batch.fit_attitude_arc", batch.fit_attitude_arc, batch.BatchOptions),
            ("batch_fit.ArcFit", batch_fit.ArcFit.__init__, batch.BatchOptions),
            ("linear._linear_fixed", linear._linear_fixed, linear.LinearOptions),
            ("integral._integral_fixed", integral._integral_fixed, integral.IntegralOptions),
            ("offset.joint.joint", joint.joint, joint.JointOptions)]
    return out


def test_no_engine_signature_repeats_its_options():
    # issue 19 item 4: an estimator's options live in its options class (defaults, checks,
    # docs); the engines and the stages inside take the object, never the options one by one
    import inspect

    bad = []
    for label, fn, cls in _engine_stages():
        params = inspect.signature(fn).parameters
        if "options" not in params:
            bad.append(f"{label}: takes no `options`")
        repeated = sorted(set(params) & set(cls.names()))
        if repeated:
            bad.append(f"{label} repeats options of {cls.__name__}: {repeated}")
        if any(p.kind is p.VAR_KEYWORD for p in params.values()):
            bad.append(f"{label} takes **kwargs (options would slip past the class)")
    assert not bad, "\n".join(bad)


def test_no_test_times_the_code():
    """Speed is measured in bench/ (ratios in one run), never asserted in a unit test: no test
    reads a stopwatch (``perf_counter``, ``process_time``, ``time.time``). ``time.monotonic``
    stays allowed for deadlines of subprocess waits."""
    tests = Path(__file__).parent
    offenders = []
    for path in sorted(tests.rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text())):
            name = (node.attr if isinstance(node, ast.Attribute)
                    else node.id if isinstance(node, ast.Name) else None)
            if name in ("perf_counter", "perf_counter_ns", "process_time") or (
                    isinstance(node, ast.Attribute) and node.attr == "time"
                    and isinstance(node.value, ast.Name) and node.value.id == "time"):
                offenders.append(f"{path.relative_to(tests)}:{node.lineno}")
    assert not offenders, f"tests that time the code (move the timing to bench/): {offenders}"


def _calls(tree):
    for node in ast.walk(tree):
        if isinstance(node, ast.Call):
            yield node


def test_one_record_of_how_observations_were_made():
    """Issue 16: no module outside observe/ parses noise specifications or rebuilds a force model
    from a record (``dynamics/`` defines ``Perturbations.from_meta``; only
    ``observe/model.py`` and ``observe/`` readers call it). Noise laws come from
    ``observe.noise.noise_from_spec`` / ``noise_from_record``; force models from
    ``obs.model.perturbations``."""
    offenders = []
    for path in sorted(PKG.rglob("*.py")):
        stage = _stage_of(path)
        if stage in ("observe", "dynamics"):
            continue
        tree = ast.parse(path.read_text())
        rel = path.relative_to(PKG)
        for call in _calls(tree):
            f = call.func
            owner = f.value.id if isinstance(f, ast.Attribute) and isinstance(
                f.value, ast.Name) else None
            name = f.attr if isinstance(f, ast.Attribute) else getattr(f, "id", None)
            if owner == "Perturbations" and name == "from_meta":
                offenders.append(f"{rel}:{call.lineno} rebuilds a force model from a record")
            if owner in ("NoiseModel", "TrackNoise") and name == "from_dict":
                offenders.append(f"{rel}:{call.lineno} parses a noise record")
            if name in ("NoiseModel", "TrackNoise") and any(k.arg is None
                                                            for k in call.keywords):
                offenders.append(f"{rel}:{call.lineno} builds a noise law from a table")
        for node in ast.walk(tree):
            if isinstance(node, ast.Compare) and any(
                    isinstance(c, ast.Constant) and c.value in ("paper-baseline", "baseline")
                    for c in [node.left, *node.comparators]) and not {"campaign", "studies"} & set(
                        rel.parts):  # there "baseline" names a campaign configuration
                offenders.append(f"{rel}:{node.lineno} compares a noise name by hand")
    assert not offenders, offenders
