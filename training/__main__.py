"""python3 -m training COMMAND ... — see docs/training.md.

  train OUT            train from scratch on synthetic data (checkpoints in OUT)
  resume OUT           continue a run (optionally with more --steps)
  finetune OUT         start from a model file or checkpoint, on recorded frames or synthetic data
  export CKPT -o F     write a checkpoint's weights as a polard model file
  random-model -o F    a model file with seeded random weights (engine checks)
  info F               what a model file holds (Python reader)
  make-recorded DIR    a small synthetic data set in the recorded-frame layout (tests, demos)
  evaluate             accuracy table of every method on the held-out set -> docs/accuracy.md
  smoke OUT            CI-sized recipe: a few steps, export, load and run in the engine
  lcd-acquire SESSION  the paper's LCD method: capture K screen poses through polard
  lcd-truth SESSION    ground truth and training pairs from an LCD session (docs/lcd-calibration.md)
  lcd-evaluate PAIRS   models before/after fine-tuning on a session's held-out poses
"""
import argparse
import json
import os
import shlex
import sys
import time
from pathlib import Path

TCMALLOC = "libtcmalloc_minimal.so.4"


def _maybe_reexec_with_tcmalloc(argv):
    """glibc malloc made large batches 3-7x slower in this VM; tcmalloc with
    TCMALLOC_RELEASE_RATE=0 fixes it. Re-exec once with it preloaded when it is installed
    (POLAR_NO_TCMALLOC=1 turns this off)."""
    if os.environ.get("POLAR_NO_TCMALLOC") == "1" or TCMALLOC in os.environ.get("LD_PRELOAD", ""):
        return
    for d in ("/usr/lib/x86_64-linux-gnu", "/usr/lib/aarch64-linux-gnu", "/usr/lib"):
        if os.path.isfile(os.path.join(d, TCMALLOC)):
            env = dict(os.environ)
            env["LD_PRELOAD"] = (env.get("LD_PRELOAD", "") + " " + TCMALLOC).strip()
            env.setdefault("TCMALLOC_RELEASE_RATE", "0")
            os.execve(sys.executable, [sys.executable, "-m", "training"] + argv, env)


def _recipe_args(p, defaults):
    p.add_argument("--steps", type=int, default=defaults.steps)
    p.add_argument("--batch", type=int, default=defaults.batch)
    p.add_argument("--tile", type=int, default=defaults.tile, help="training tile edge (even)")
    p.add_argument("--lr", type=float, default=defaults.lr)
    p.add_argument("--lr-final", type=float, default=defaults.lr_final)
    p.add_argument("--decay-fraction", type=float, default=defaults.decay_fraction,
                   help="lr decays geometrically to --lr-final over this last fraction of the steps")
    p.add_argument("--seed", type=int, default=defaults.seed)
    p.add_argument("--threads", type=int, default=defaults.threads, help="torch threads (default 1)")
    p.add_argument("--checkpoint-every", type=int, default=defaults.checkpoint_every)
    p.add_argument("--validate-every", type=int, default=defaults.validate_every, help="0 = never")
    p.add_argument("--validation-tiles", type=int, default=defaults.validation_tiles)
    p.add_argument("--log-every", type=int, default=defaults.log_every)
    p.add_argument("--name", default=defaults.name, help="model name written into the model file")
    p.add_argument("--notes", default="", help="free text for the model file's provenance")
    p.add_argument("--max-minutes", type=float, default=None,
                   help="stop (with a checkpoint) after this wall time; resume later")
    p.add_argument("--no-photos", action="store_true", help="synthetic data from procedural images only")
    p.add_argument("--dolp-floor", type=_dolp_floor, default=defaults.dolp_floor,
                   help="the angle loss ignores pixels whose true DoLP is below this (default %(default)g)")


def _dolp_floor(text):
    try:
        v = float(text)
    except ValueError:
        v = -1.0
    if not 0.0 <= v < 1.0:
        raise argparse.ArgumentTypeError("%r: expected a DoLP in [0, 1)" % text)
    return v


def _recipe_from(a, **extra):
    from .trainer import Recipe
    return Recipe(steps=a.steps, batch=a.batch, tile=a.tile, lr=a.lr, lr_final=a.lr_final,
                  decay_fraction=a.decay_fraction, seed=a.seed, threads=a.threads,
                  checkpoint_every=a.checkpoint_every, validate_every=a.validate_every,
                  validation_tiles=a.validation_tiles, log_every=a.log_every, name=a.name, notes=a.notes,
                  photos=not a.no_photos, dolp_floor=a.dolp_floor, **extra)


def _check_tile(a):
    if a.tile < 16 or a.tile % 2:
        sys.exit("--tile %d: expected an even number >= 16" % a.tile)


def cmd_train(a):
    from . import trainer
    _check_tile(a)
    result = trainer.train(a.out, _recipe_from(a), max_minutes=a.max_minutes)
    print(json.dumps(result, indent=1))


def cmd_resume(a):
    from . import trainer
    recipe = None
    if a.steps or a.threads or a.lr_final or a.dolp_floor is not None:
        recipe = trainer.Recipe(**trainer.load_checkpoint(Path(a.out) / "checkpoint.pt")["recipe"])
        recipe.steps = a.steps or recipe.steps
        recipe.threads = a.threads or recipe.threads
        recipe.lr_final = a.lr_final or recipe.lr_final
        if a.dolp_floor is not None:
            recipe.dolp_floor = a.dolp_floor
    print(json.dumps(trainer.train(a.out, recipe, resume=True, max_minutes=a.max_minutes), indent=1))


def cmd_finetune(a):
    from . import trainer
    _check_tile(a)
    if not 0.0 <= a.synthetic_mix < 1.0:
        sys.exit("--synthetic-mix %g: expected a share in [0, 1)" % a.synthetic_mix)
    if a.synthetic_mix and not a.recorded:
        sys.exit("--synthetic-mix needs --recorded (without it the fine-tune is all synthetic)")
    r = _recipe_from(a, recorded=a.recorded or "", val_fraction=a.val_fraction, init=a.init,
                     camera_serial=a.camera_serial, train_only=a.train_only, synthetic_mix=a.synthetic_mix)
    print(json.dumps(trainer.train(a.out, r, max_minutes=a.max_minutes), indent=1))


def cmd_export(a):
    from . import pfadn_torch, trainer
    ck = trainer.load_checkpoint(a.checkpoint)
    r = trainer.Recipe(**ck["recipe"])
    net = pfadn_torch.PFADN()
    net.load_state_dict(ck["network"])
    notes = trainer.recipe_text(r, ck["step"]) + (("; " + a.notes) if a.notes else "")
    trainer.export_model(net, ck["conventions"], a.output, a.name or r.name,
                         "polard training/pfadn_torch.py from " + ck["start"], trainer.training_data_text(r), notes,
                         a.camera_serial if a.camera_serial is not None else r.camera_serial)
    print("wrote %s (step %d of %d)" % (a.output, ck["step"], r.steps))


def cmd_random_model(a):
    from . import pfadn_torch, trainer
    net = pfadn_torch.random_network(a.seed)
    trainer.export_model(net, trainer.default_conventions(), a.output, a.name or "pfadn-random-%d" % a.seed,
                         "seeded random weights (training/pfadn_torch.random_network, seed %d)" % a.seed,
                         "none (untrained)", "for engine agreement checks only")
    print("wrote " + a.output)


def cmd_info(a):
    from . import model_file
    m = model_file.load_model_file(a.model)
    params = sum(t.size for t in m.tensors.values())
    print("%s: name %s, %d parameters, input scale %g, layout %s, AoLP %+d*0.5*atan2(v,u), intensity %s"
          % (a.model, m.name, params, m.input_scale, m.cell_angles(), m.aolp_sign, m.intensity_meaning))
    for k, v in vars(m.provenance).items():
        print("  %-14s %s" % (k, v or "-"))


def cmd_make_recorded(a):
    import cv2
    from . import engine_cli, synthetic
    out = Path(a.directory)
    out.mkdir(parents=True, exist_ok=True)
    for i in range(a.count):
        s = synthetic.make_sample("held_out" if a.held_out else "train", a.seed, i, (a.height, a.width),
                                  phase=(a.phase_dx, a.phase_dy), bits=12, photos=[] if a.no_photos else None)
        d = out / ("frame%04d" % i)
        d.mkdir(exist_ok=True)
        cv2.imwrite(str(d / "mosaic.png"), (s.mosaic * 4095 + 0.5).astype("uint16"))
        for k in ("s0", "aolp", "dolp"):
            engine_cli.write_float_tiff(d / ("truth_%s.tiff" % k), getattr(s, k))
        (d / "meta.json").write_text(json.dumps({"bits": 12, "phase": "%d,%d" % (a.phase_dx, a.phase_dy),
                                                 "source": s.source}) + "\n")
    print("wrote %d frames to %s" % (a.count, out))


def cmd_evaluate(a):
    from . import evaluate
    models = []
    for spec in a.model or []:
        label, _, path = spec.partition("=")
        if not path:
            label, path = Path(spec).stem, spec
        models.append((label, path))
    build = os.environ.get("POLAR_BUILD_DIR", "build")
    repo = str(Path(__file__).resolve().parent.parent)
    if os.path.isabs(build) and build.startswith(repo + os.sep):
        build = os.path.relpath(build, repo)
    command = "POLAR_BUILD_DIR=%s training/evaluate %s" % (shlex.quote(build),
                                                           " ".join(shlex.quote(x) for x in a.argv[1:]))
    if a.command_text:
        command = a.command_text
    precisions = [x for x in a.precisions.split(",") if x]
    if "fp32" not in precisions:
        precisions.insert(0, "fp32")  # the reduced precisions' loss is against fp32
    rows, text = evaluate.run(a.set_dir, a.output, a.count, (a.size, a.size), models, not a.no_default,
                              None if a.no_keras else a.keras_dir, a.threads, command,
                              log=lambda s: print(s, file=sys.stderr, flush=True), precisions=precisions)
    print(text)


def cmd_smoke(a):
    """Seconds-sized end-to-end check: train a few steps, export, load in the engine."""
    import numpy as np
    from . import engine_cli, model_file, pfadn_torch, synthetic, trainer
    t0 = time.time()
    r = trainer.Recipe(steps=a.steps, batch=4, tile=64, checkpoint_every=a.steps, validate_every=a.steps,
                       validation_tiles=2, log_every=1, name="pfadn-smoke", seed=a.seed, photos=not a.no_photos)
    result = trainer.train(a.out, r, quiet=True)
    model = Path(a.out) / "model.pfadn"
    m = model_file.load_model_file(model)
    print("trained %d steps in %.1f s -> %s (%s)" % (result["step"], time.time() - t0, model, m.provenance.notes))
    if not engine_cli.available():
        print("polarctl not found at %s: engine check skipped" % engine_cli.polarctl_path())
        return
    print(engine_cli.model_info(model).splitlines()[0])
    s = synthetic.make_sample("held_out", 1, 0, (96, 128), photos=[])
    e = engine_cli.demosaic(s.mosaic, "pfadn", model, all_planes=True)
    p = pfadn_torch.demosaic(pfadn_torch.load_weights(pfadn_torch.PFADN(), m), m, s.mosaic)
    diff = float(np.abs(e["s0"] - p["s0"]).max())
    print("engine ran the exported model: max |S0 engine - S0 torch| = %.2e; total %.1f s" % (diff, time.time() - t0))
    if diff > 1e-4:
        sys.exit("engine and PyTorch disagree")


def main(argv=None):
    argv = list(sys.argv[1:] if argv is None else argv)
    from .trainer import Recipe
    ap = argparse.ArgumentParser(prog="python3 -m training", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="command", required=True)

    p = sub.add_parser("train", help="train from scratch on synthetic data")
    p.add_argument("out", help="run directory (checkpoint.pt, model.pfadn, log.jsonl)")
    _recipe_args(p, Recipe())
    p.set_defaults(func=cmd_train)

    p = sub.add_parser("resume", help="continue a run from its checkpoint")
    p.add_argument("out")
    p.add_argument("--steps", type=int, default=0, help="new total number of steps (default: the recipe's)")
    p.add_argument("--threads", type=int, default=0,
                   help="torch threads from now on (default: the recipe's); changes speed (results only to rounding)")
    p.add_argument("--lr-final", type=float, default=0.0,
                   help="new final lr of the decay (default: the recipe's); best changed before the decay begins")
    p.add_argument("--dolp-floor", type=_dolp_floor, default=None,
                   help="new DoLP floor of the angle loss from now on (default: the recipe's)")
    p.add_argument("--max-minutes", type=float, default=None)
    p.set_defaults(func=cmd_resume)

    ft = Recipe(steps=2000, lr=1e-4, lr_final=1e-5, decay_fraction=0.5, name="pfadn-finetuned", validate_every=200)
    p = sub.add_parser("finetune", help="fine-tune a model on recorded frames (or synthetic data)")
    p.add_argument("out")
    p.add_argument("--init", required=True, help="model file (.pfadn) or checkpoint (.pt) to start from")
    p.add_argument("--recorded", help="directory of recorded frames, or a recording REC.h5 with truth_* planes "
                                       "(docs/training.md); default synthetic")
    p.add_argument("--val-fraction", type=float, default=0.25)
    p.add_argument("--camera-serial", default="", help="the camera this model is for (provenance)")
    p.add_argument("--train-only", default="", choices=("", "angle"),
                   help="'angle': train the angle branch only, S0 stays the starting model's (default: every weight)")
    p.add_argument("--synthetic-mix", type=float, default=0.0,
                   help="with --recorded: share of each batch drawn from the synthetic training data (training "
                        "split), in [0, 1) (default 0)")
    _recipe_args(p, ft)
    p.set_defaults(func=cmd_finetune)

    p = sub.add_parser("export", help="write a checkpoint as a polard model file")
    p.add_argument("checkpoint")
    p.add_argument("-o", "--output", required=True)
    p.add_argument("--name", default="")
    p.add_argument("--camera-serial", default=None)
    p.add_argument("--notes", default="")
    p.set_defaults(func=cmd_export)

    p = sub.add_parser("random-model", help="model file with seeded random weights")
    p.add_argument("-o", "--output", required=True)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--name", default="")
    p.set_defaults(func=cmd_random_model)

    p = sub.add_parser("info", help="show a model file")
    p.add_argument("model")
    p.set_defaults(func=cmd_info)

    p = sub.add_parser("make-recorded", help="synthetic frames in the recorded-frame layout")
    p.add_argument("directory")
    p.add_argument("--count", type=int, default=4)
    p.add_argument("--width", type=int, default=256)
    p.add_argument("--height", type=int, default=192)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--phase-dx", type=int, default=0, choices=(0, 1))
    p.add_argument("--phase-dy", type=int, default=0, choices=(0, 1))
    p.add_argument("--held-out", action="store_true", help="use the held-out photos and seed stream")
    p.add_argument("--no-photos", action="store_true", help="procedural images only")
    p.set_defaults(func=cmd_make_recorded)

    p = sub.add_parser("evaluate", help="accuracy table on the held-out set (docs/accuracy.md)")
    p.add_argument("--set-dir", default=os.path.join(os.environ.get("TMPDIR", "/tmp"), "polard-eval-set"))
    p.add_argument("--output", default=None, help="markdown file to write, e.g. docs/accuracy.md")
    p.add_argument("--count", type=int, default=32)
    p.add_argument("--size", type=int, default=256)
    p.add_argument("--model", action="append", help="NAME=FILE.pfadn (repeatable)")
    p.add_argument("--no-default", action="store_true", help="leave out models/pfadn-default.pfadn")
    p.add_argument("--keras-dir", default=os.path.join(os.environ.get("POLAR_SHARED_DIR", "/work/shared"), "models"),
                   help="import and evaluate the authors' *.h5 found here (skipped when absent)")
    p.add_argument("--no-keras", action="store_true")
    p.add_argument("--threads", type=int, default=1, help="pfadn engine threads")
    p.add_argument("--precisions", default="fp32",
                   help="PFADN layer precisions to evaluate, e.g. fp32,bf16 (polarctl demosaic --precision); "
                        "each reduced one gets its loss against fp32")
    p.add_argument("--command-text", default=None, help=argparse.SUPPRESS)
    p.set_defaults(func=cmd_evaluate)

    p = sub.add_parser("smoke", help="CI-sized train/export/engine check (seconds)")
    p.add_argument("out")
    p.add_argument("--steps", type=int, default=3)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--no-photos", action="store_true", help="procedural images only (no photo loading)")
    p.set_defaults(func=cmd_smoke)

    from .lcd import cli as lcd_cli
    lcd_cli.add_commands(sub, argv[0] if argv else None)

    a = ap.parse_args(argv)
    a.argv = argv
    if a.command in ("train", "resume", "finetune"):
        _maybe_reexec_with_tcmalloc(argv)
    a.func(a)


if __name__ == "__main__":
    main()
