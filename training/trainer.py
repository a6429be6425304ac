"""Training, resuming and fine-tuning PFADN; checkpoints; export to the engine's model file.

An output directory holds:
  checkpoint.pt     the latest state (network, Adam, step, recipe, model conventions),
                    written atomically every `checkpoint_every` steps and at the end
  model.pfadn       the weights of that state as a polard model file, with provenance
  log.jsonl         one JSON line per logged step (losses, lr, speed) and per validation
  recipe.json       the recipe as given
Resuming continues from checkpoint.pt with the same recipe (optionally more steps); every
batch is a pure function of (seed, step), so a resumed run sees the data an uninterrupted
run would have seen.
"""
import json
import math
import os
import sys
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np
import torch

from . import loss as loss_mod
from . import metrics, model_file, pfadn_torch, sources, synthetic
from .recorded import RecordedDataset, describe as describe_recorded

CHECKPOINT_FORMAT = "polard-pfadn-checkpoint-1"


@dataclass
class Recipe:
    steps: int = 20000
    batch: int = 16
    tile: int = 128
    lr: float = 1e-3
    lr_final: float = 1e-4
    decay_fraction: float = 1.0 / 3.0  # lr decays geometrically to lr_final over this last part
    seed: int = 0
    checkpoint_every: int = 250
    validate_every: int = 1000
    validation_tiles: int = 32
    log_every: int = 25
    threads: int = 1
    photos: bool = True       # synthetic data with photos (False: procedural images only)
    recorded: str = ""        # fine-tuning: directory of recorded frames (recorded.py); "" = synthetic
    val_fraction: float = 0.25
    init: str = ""            # model file or checkpoint the weights start from; "" = random
    init_seed: int = 0
    camera_serial: str = ""
    name: str = "pfadn-polard"
    notes: str = ""
    gamma: float = loss_mod.GAMMA
    beta: float = loss_mod.BETA
    dolp_floor: float = loss_mod.DOLP_FLOOR  # L_A ignores pixels whose true DoLP is below this
    train_only: str = ""      # "" = every weight; "angle" = the angle branch only (TRAIN_ONLY)
    synthetic_mix: float = 0.0  # fine-tuning on recorded frames: share of each batch drawn from the
    #                             synthetic training data (training split, seed stream r.seed), [0, 1)


# Recipe.train_only: which parameters are trained. "angle": the angle branch (ang_*, head_*), the
# mosaiced-conv blocks and the intensity branch stay as they start, so S0 is exactly the
# starting model's (a fine-tune for the angle that cannot change S0 anywhere).
TRAIN_ONLY = {"": None, "angle": ("ang_", "head_")}


def trained_parameters(net, r):
    """The parameters Adam updates under r.train_only; the others get requires_grad False."""
    if r.train_only not in TRAIN_ONLY:
        raise ValueError("train_only %r; accepted: %s" % (r.train_only, ", ".join(repr(k) for k in TRAIN_ONLY)))
    prefixes = TRAIN_ONLY[r.train_only]
    out = []
    for name, p in net.named_parameters():
        p.requires_grad_(prefixes is None or name.startswith(prefixes))
        if p.requires_grad:
            out.append(p)
    return out


def learning_rate(r, step):
    """Adam's lr at `step` (0-based): r.lr, then geometric decay to r.lr_final over the last
    decay_fraction of the steps."""
    start = int(round(r.steps * (1.0 - r.decay_fraction)))
    if step < start or r.steps - start <= 1:
        return r.lr
    t = min((step - start) / float(r.steps - 1 - start), 1.0)
    return r.lr * (r.lr_final / r.lr) ** t


def default_conventions():
    return {"input_scale": 1.0, "mosaic_phase": [0, 0], "aolp_sign": 1, "intensity_meaning": "s0"}


def conventions_of(m):
    return {"input_scale": float(m.input_scale), "mosaic_phase": list(m.mosaic_phase),
            "aolp_sign": int(m.aolp_sign), "intensity_meaning": m.intensity_meaning}


def model_meta(conv, name="", provenance=None):
    """A ModelFile without tensors carrying the conventions (for targets and inference)."""
    return model_file.ModelFile(name=name, input_scale=conv["input_scale"], mosaic_phase=tuple(conv["mosaic_phase"]),
                                aolp_sign=conv["aolp_sign"], intensity_meaning=conv["intensity_meaning"],
                                provenance=provenance or model_file.Provenance())


def load_checkpoint(path):
    ck = torch.load(str(path), map_location="cpu")
    if not isinstance(ck, dict) or ck.get("format") != CHECKPOINT_FORMAT:
        raise ValueError("%s is not a polard PFADN checkpoint" % path)
    # Checkpoints from before the floor was a recipe setting were trained with the old one.
    ck["recipe"].setdefault("dolp_floor", loss_mod.LEGACY_DOLP_FLOOR)
    return ck


def initial_network(r):
    """(network, conventions, description of the starting point)."""
    if not r.init:
        torch.manual_seed(r.init_seed)
        return pfadn_torch.PFADN(), default_conventions(), "random initialisation (seed %d)" % r.init_seed
    if str(r.init).endswith(".pt"):
        ck = load_checkpoint(r.init)
        net = pfadn_torch.PFADN()
        net.load_state_dict(ck["network"])
        return net, ck["conventions"], "checkpoint %s (step %d)" % (r.init, ck["step"])
    m = model_file.load_model_file(r.init)
    net = pfadn_torch.load_weights(pfadn_torch.PFADN(), m)
    src = m.provenance.source or "unknown source"
    return net, conventions_of(m), "model file %s ('%s', %s)" % (os.path.basename(r.init), m.name, src)


def synthetic_count(r):
    """Samples of each batch drawn from the synthetic training data (0 without recorded frames)."""
    if not 0.0 <= r.synthetic_mix < 1.0:
        raise ValueError("synthetic_mix %r: accepted [0, 1)" % r.synthetic_mix)
    n = int(round(r.synthetic_mix * r.batch)) if r.recorded else 0
    if n and n >= r.batch:
        raise ValueError("synthetic_mix %g of a batch of %d leaves no recorded sample" % (r.synthetic_mix, r.batch))
    return n


def training_data_text(r):
    if r.recorded:
        text = describe_recorded(r.recorded) + ", training split (val fraction %.2f)" % r.val_fraction
        if synthetic_count(r):
            text += ("; mixed with synthetic data (training/synthetic.py, training split): %d of each batch of %d"
                     % (synthetic_count(r), r.batch))
        return text
    photos = sources.photo_paths("train") if r.photos else []
    packages = sorted({p[1] + " (" + p[2] + ")" for p in photos})
    return ("synthetic (training/synthetic.py): S0 from %d photos of %s, training split, and procedural "
            "dead leaves and gratings; smooth, piecewise and edge-following AoLP/DoLP; IMX250MZR mosaic, "
            "S0 up to full scale 2, shot+read noise, 8/12-bit quantisation; %dx%d tiles"
            % (len(photos), ", ".join(packages) or "no photo packages", r.tile, r.tile))


def recipe_text(r, step):
    return ("recipe: %d of %d steps, batch %d, tiles %d, Adam lr %g -> %g over the last %.0f%%, seed %d, "
            "loss gamma %.2f beta %.2f (L1+SSIM on intensity, L2 on the doubled-angle vector where DoLP >= %g)%s"
            % (step, r.steps, r.batch, r.tile, r.lr, r.lr_final, 100 * r.decay_fraction, r.seed, r.gamma, r.beta,
               r.dolp_floor, "; only the %s branch trained" % r.train_only if r.train_only else "")
            + ("; synthetic mix %g" % r.synthetic_mix if synthetic_count(r) else ""))


def export_model(net, conv, path, name, source, training_data, notes="", camera_serial="", date=None):
    m = model_meta(conv, name, model_file.Provenance(
        source=source, training_data=training_data, date=date or model_file.today(), camera_serial=camera_serial,
        tool="polard training (python3 -m training, PyTorch %s)" % torch.__version__, notes=notes))
    m.tensors = pfadn_torch.export_tensors(net)
    model_file.save_model_file(m, path)
    return m


class Progress:
    """tqdm on a terminal, otherwise one line every log_every steps (log files stay readable)."""

    def __init__(self, total, initial, log_every):
        self.bar = None
        self.log_every = log_every
        if sys.stderr.isatty():
            try:
                from tqdm import tqdm
                self.bar = tqdm(total=total, initial=initial, unit="step", dynamic_ncols=True)
            except ImportError:
                pass
        self.total = total

    def update(self, step, text):
        if self.bar is not None:
            self.bar.update(1)
            self.bar.set_postfix_str(text, refresh=False)
        elif (step + 1) % self.log_every == 0 or step + 1 == self.total:
            print("step %d/%d %s" % (step + 1, self.total, text), file=sys.stderr, flush=True)

    def message(self, text):
        if self.bar is not None:
            self.bar.write(text, file=sys.stderr)
        else:
            print(text, file=sys.stderr, flush=True)

    def close(self):
        if self.bar is not None:
            self.bar.close()


def validation_set(r, conv):
    """Fixed validation tiles (mosaic, s0, aolp, dolp[, mask]): held-out synthetic tiles, or the
    recorded validation frames (a masked frame with its mask: validated inside it)."""
    if r.recorded:
        ds = RecordedDataset(r.recorded, split="val", val_fraction=r.val_fraction)
        return [(m, s0, a, d) + ((k,) if k is not None else ())
                for _, m, s0, a, d, k in ds.whole_frames(tuple(conv["mosaic_phase"]), with_mask=True)]
    out = []
    photos = None if r.photos else []
    for i in range(r.validation_tiles):
        s = synthetic.make_sample("held_out", 1000 + r.seed, i, (r.tile, r.tile), phase=tuple(conv["mosaic_phase"]),
                                  photos=photos)
        out.append((s.mosaic, s.s0, s.aolp, s.dolp))
    return out


def validate(net, conv, tiles):
    meta = model_meta(conv)
    qs = []
    net.eval()
    for m, s0, a, d, *mask in tiles:
        p = pfadn_torch.demosaic(net, meta, m, phase=tuple(conv["mosaic_phase"]))
        if mask:
            from .lcd.evaluate import measure_masked
            qs.append(measure_masked(p["s0"], p["aolp"], p["dolp"], s0, a, d, mask[0]))
        else:
            qs.append(metrics.measure(p["s0"], p["aolp"], p["dolp"], s0, a, d))
    net.train()
    return {"val_s0_psnr_db": float(np.mean([q.s0_psnr_db for q in qs])),
            "val_s0_mae": float(np.mean([q.s0_mae for q in qs])),
            "val_aolp_mae_deg_masked": float(np.mean([q.aolp_mae_deg_masked for q in qs])),
            "val_aolp_mae_deg": float(np.mean([q.aolp_mae_deg for q in qs]))}


def _mixed(recorded, syn):
    """A recorded batch followed by synthetic samples; a recorded mask gets ones (train everywhere)
    for the synthetic samples."""
    out = {k: np.concatenate([recorded[k], syn[k]]) for k in ("mosaic", "s0", "aolp", "dolp")}
    if "mask" in recorded:
        out["mask"] = np.concatenate([recorded["mask"], np.ones_like(syn["s0"])])
    return out


def _atomic_torch_save(obj, path):
    tmp = str(path) + ".tmp"
    torch.save(obj, tmp)
    os.replace(tmp, str(path))


def train(out_dir, recipe=None, resume=False, max_minutes=None, quiet=False):
    """Runs (or resumes) a training run in out_dir; returns the final state summary."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    ck_path = out / "checkpoint.pt"
    torch.set_num_threads(max(1, int((recipe.threads if recipe else 1))))
    if resume:
        ck = load_checkpoint(ck_path)
        r = Recipe(**ck["recipe"])
        if recipe is not None:
            r.steps = recipe.steps  # a resumed run may be extended
            r.threads = recipe.threads  # or moved to a machine with more cores
            r.lr_final = recipe.lr_final
            r.dolp_floor = recipe.dolp_floor
        torch.set_num_threads(max(1, r.threads))
        net = pfadn_torch.PFADN()
        net.load_state_dict(ck["network"])
        conv, start_desc, step = ck["conventions"], ck["start"], ck["step"]
        opt = torch.optim.Adam(trained_parameters(net, r), lr=learning_rate(r, step))
        opt.load_state_dict(ck["optimizer"])
        elapsed_before = ck.get("elapsed_s", 0.0)
    else:
        if ck_path.exists():
            raise FileExistsError("%s already holds a run (checkpoint.pt): resume it or use another directory" % out)
        r = recipe or Recipe()
        net, conv, start_desc = initial_network(r)
        step = 0
        opt = torch.optim.Adam(trained_parameters(net, r), lr=r.lr)
        elapsed_before = 0.0
        (out / "recipe.json").write_text(json.dumps(asdict(r), indent=2) + "\n")
    meta = model_meta(conv)
    data = RecordedDataset(r.recorded, "train", r.val_fraction) if r.recorded else None
    n_syn = synthetic_count(r)
    photos = None if (r.recorded and not n_syn) else (sources.load_photos("train") if r.photos else [])
    val_tiles = validation_set(r, conv) if r.validate_every > 0 else []
    log = open(out / "log.jsonl", "a")
    progress = None if quiet else Progress(r.steps, step, r.log_every)
    t_start = time.time()
    last_val = {}
    speed_t, speed_n = time.time(), 0

    def save(step_done):
        state = {"format": CHECKPOINT_FORMAT, "network": net.state_dict(), "optimizer": opt.state_dict(),
                 "step": step_done, "recipe": asdict(r), "conventions": conv, "start": start_desc,
                 "elapsed_s": elapsed_before + time.time() - t_start, "last_validation": last_val}
        _atomic_torch_save(state, ck_path)
        source = "polard training/pfadn_torch.py from " + start_desc
        notes = recipe_text(r, step_done)
        if last_val:
            notes += "; validation: S0 PSNR %.2f dB, AoLP MAE %.3f deg (DoLP >= 0.05)" % (
                last_val["val_s0_psnr_db"], last_val["val_aolp_mae_deg_masked"])
        if r.notes:
            notes += "; " + r.notes
        export_model(net, conv, out / "model.pfadn", r.name, source, training_data_text(r), notes, r.camera_serial)

    net.train()
    stopped_early = False
    while step < r.steps:
        lr = learning_rate(r, step)
        for g in opt.param_groups:
            g["lr"] = lr
        if data is not None:
            b = data.batch(np.random.default_rng([r.seed, step]), r.batch - n_syn, r.tile, tuple(conv["mosaic_phase"]))
            if n_syn:
                b = _mixed(b, synthetic.make_batch("train", r.seed, step * n_syn, n_syn, (r.tile, r.tile),
                                                   photos=photos))
        else:
            b = synthetic.make_batch("train", r.seed, step * r.batch, r.batch, (r.tile, r.tile), photos=photos)
        x = torch.from_numpy(b["mosaic"]) * float(conv["input_scale"])
        s0, aolp, dolp = (torch.from_numpy(b[k]) for k in ("s0", "aolp", "dolp"))
        mask = torch.from_numpy(b["mask"]) if "mask" in b else None  # recorded frames with a mask only
        ti, tuv = loss_mod.targets(meta, s0, aolp)
        intensity, uv = net(x)
        total, l_i, l_a = loss_mod.pfadn_loss(intensity, uv, ti, tuv, dolp, 2.0 / meta.intensity_to_s0(),
                                              gamma=r.gamma, beta=r.beta, dolp_floor=r.dolp_floor, mask=mask)
        opt.zero_grad(set_to_none=True)
        total.backward()
        opt.step()
        step += 1
        speed_n += r.batch
        if step % r.log_every == 0 or step == r.steps:
            sps = speed_n / max(time.time() - speed_t, 1e-9)
            speed_t, speed_n = time.time(), 0
            log.write(json.dumps({"step": step, "loss": float(total), "loss_intensity": float(l_i),
                                  "loss_angle": float(l_a), "lr": lr, "samples_per_s": round(sps, 2)}) + "\n")
            log.flush()
        if progress:
            progress.update(step - 1, "loss %.4f (I %.4f, A %.4f) lr %.1e" % (float(total), float(l_i), float(l_a), lr))
        if val_tiles and (step % r.validate_every == 0 or step == r.steps):
            last_val = validate(net, conv, val_tiles)
            log.write(json.dumps(dict(step=step, **last_val)) + "\n")
            log.flush()
            if progress:
                progress.message("validation at step %d: S0 PSNR %.2f dB, AoLP MAE %.3f deg (masked), %.3f deg (all)"
                                 % (step, last_val["val_s0_psnr_db"], last_val["val_aolp_mae_deg_masked"],
                                    last_val["val_aolp_mae_deg"]))
        if step % r.checkpoint_every == 0 or step == r.steps:
            save(step)
        if max_minutes is not None and time.time() - t_start > 60 * max_minutes and step < r.steps:
            save(step)
            stopped_early = True
            break
    if progress:
        progress.close()
    log.close()
    if step == r.steps and not (out / "model.pfadn").exists():
        save(step)
    return {"step": step, "steps": r.steps, "stopped_early": stopped_early, "validation": last_val,
            "checkpoint": str(ck_path), "model": str(out / "model.pfadn"),
            "elapsed_s": elapsed_before + time.time() - t_start}
