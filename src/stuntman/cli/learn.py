"""``stuntman learn``: sample controller outcomes, train pre-condition classifiers, the paper's Table 1."""

from __future__ import annotations

import json
import platform
from pathlib import Path
from typing import Optional

import typer

from stuntman.cli import body_options, vary_options
from stuntman.cli.common import fail as _fail

learn_app = typer.Typer(no_args_is_help=True, help="Learned pre-conditions (paper section 4.2).")


@learn_app.command("sample")
def sample_cmd(
    controller: str = typer.Argument(..., help="Controller to sample."),
    n: int = typer.Option(1000, "--n", help="Number of episodes."),
    out: Path = typer.Option(..., help="Dataset directory (resumes if it holds the same dataset)."),
    character: str = typer.Option("terminator2d", help="Character kind."),
    seed: int = typer.Option(0),
    workers: Optional[int] = typer.Option(None, help="Local worker processes (default: all cores)."),
    chunk: int = typer.Option(50, help="Episodes per chunk file."),
    ray: Optional[str] = typer.Option(None, "--ray", help="Run on Ray: 'auto', 'local' or a cluster address."),
    variant: Optional[str] = typer.Option(None, help="Named start variant of the controller (e.g. prone)."),
    force_max: Optional[float] = typer.Option(None, help="Override: max pelvis force (N)."),
    offset_max: Optional[float] = typer.Option(None, help="Override: max PD target offset (rad)."),
    height: Optional[float] = body_options.HEIGHT,
    mass: Optional[float] = body_options.MASS,
    sex: Optional[str] = body_options.SEX,
    torque_velocity: Optional[bool] = body_options.TORQUE_VELOCITY,
    floor_contact: Optional[str] = body_options.FLOOR_CONTACT,
    vary: bool = vary_options.VARY,
    height_range: Optional[str] = vary_options.HEIGHT_RANGE,
    bmi_range: Optional[str] = vary_options.BMI_RANGE,
    friction_range: Optional[str] = vary_options.FRICTION_RANGE,
    sexes: Optional[str] = vary_options.SEXES,
    vary_spec: Optional[Path] = vary_options.VARY_SPEC,
) -> None:
    """Sample labelled episodes (paper 4.2.2) into chunked files, in parallel, resumable."""
    from stuntman.learn.episode import PerturbationBounds
    from stuntman.learn.sampling import DEFAULT_SAMPLING_BOUNDS, DatasetError, sample

    bounds = None
    if force_max is not None or offset_max is not None:
        b = DEFAULT_SAMPLING_BOUNDS
        bounds = PerturbationBounds(force_max if force_max is not None else b.force_max_n, b.duration_s,
                                    offset_max if offset_max is not None else b.target_offset_rad)
    try:
        body = body_options.character_kwargs(height, mass, sex) or None
        lim = body_options.limits(torque_velocity, floor_contact) or None
        dist = vary_options.distribution(vary, height_range, bmi_range, friction_range, sexes, vary_spec)
        if dist is not None:
            typer.echo(f"bodies and floors drawn per episode: {dist.describe()}")
        r = sample(controller, character, n, out, seed=seed, bounds=bounds, workers=workers, chunk=chunk, ray=ray,
                   progress=True, variant=variant, body=body, vary=dist, limits=lim)
    except (DatasetError, KeyError, ValueError) as e:
        _fail(e.args[0] if e.args else str(e))
        return
    typer.echo(f"{r.n} episodes in {r.out} ({r.made} made now, {r.n - r.made} resumed); "
               f"{r.episodes_per_s:.1f} episodes/s on {r.workers} worker(s)")


@learn_app.command("train")
def train_cmd(
    dataset: Path = typer.Argument(..., help="Training dataset directory."),
    out: Path = typer.Option(..., help="Model file to write (.skops)."),
    kernel: str = typer.Option("poly", help="SVM kernel: poly, rbf or linear."),
    test: Optional[Path] = typer.Option(None, help="Independent test dataset directory."),
    force: bool = typer.Option(False, "--force", help="Overwrite an existing model file at --out."),
) -> None:
    """Train an SVM pre-condition (and the NN baseline for comparison); save it with skops."""
    import mujoco
    import numpy as np
    import sklearn

    from stuntman.learn.classify import KERNELS, train_nn, train_svm
    from stuntman.learn.modelfile import ModelFileError, check_model_out, save_model
    from stuntman.learn.sampling import DatasetError, load

    if kernel not in KERNELS:
        _fail(f"unknown kernel {kernel!r}; valid: {', '.join(KERNELS)}")
    try:
        check_model_out(out, force)  # before the work: a bad --out must not cost a training run
        tr = load(dataset)
        te = load(test) if test is not None else None
    except (DatasetError, ModelFileError) as e:
        _fail(str(e))
        return
    for w in tr.warnings + (te.warnings if te is not None else []):
        typer.echo(f"warning: {w}", err=True)
    if te is not None and (te.manifest["controller"], te.manifest["character"]) != \
            (tr.manifest["controller"], tr.manifest["character"]):
        _fail("the test set was sampled for another controller or character than the training set")
    try:
        svm = train_svm(tr.X, tr.y, kernel)
        nn = train_nn(tr.X, tr.y)
    except ValueError as e:
        _fail(str(e))
        return
    acc = {"cv": svm.cv_accuracy}
    if te is not None:
        acc.update(svm=svm.accuracy(te.X, te.y), nn=nn.accuracy(te.X, te.y))
    meta = {"controller": tr.manifest["controller"], "character": tr.manifest["character"],
            "feature_spec": tr.manifest["feature_spec"], "feature_names": tr.manifest["feature_names"],
            "classifier": svm.kind, "params": svm.params, "n_train": int(tr.n),
            "n_train_success": int((tr.y > 0).sum()), "n_test": int(te.n) if te is not None else 0,
            "accuracy": acc, "train_seconds": svm.train_seconds, "dataset_seed": tr.manifest["seed"],
            "versions": {"mujoco": mujoco.__version__, "numpy": np.__version__, "scikit-learn": sklearn.__version__,
                         "python": platform.python_version()}}
    try:
        save_model(out, svm, meta)
    except OSError as e:
        _fail(f"cannot write {out}: {e.strerror or e}")
    typer.echo(json.dumps({k: meta[k] for k in ("controller", "character", "classifier", "params", "n_train",
                                                "accuracy", "train_seconds")}, indent=2))
    typer.echo(f"model written to {out}")


@learn_app.command("table1")
def table1_cmd(
    out: Path = typer.Option(Path("runs/table1"), help="Directory for datasets and the table."),
    scale: float = typer.Option(1.0, help="Fraction of the paper's set sizes (e.g. 0.05 for a quick run)."),
    workers: Optional[int] = typer.Option(None, help="Local worker processes."),
) -> None:
    """Sample, train and test the nine controllers of the paper's Table 1; print and write CSV + Markdown."""
    from stuntman.learn.sampling import DatasetError
    from stuntman.learn.table1 import markdown, run_table1

    if not 0 < scale <= 10:
        _fail("--scale must be in (0, 10]")
    try:
        rows = run_table1(out, scale=scale, workers=workers, progress=True)
    except DatasetError as e:  # e.g. a damaged dataset.json or a directory made with other arguments
        _fail(str(e))
        return
    typer.echo(markdown(rows))
    typer.echo(f"written: {out / 'table1.csv'}, {out / 'table1.md'}")


def register(app: typer.Typer) -> None:
    app.add_typer(learn_app, name="learn")
