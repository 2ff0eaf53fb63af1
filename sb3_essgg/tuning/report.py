"""``python -m sb3_essgg.tuning.report --storage URL --study-name NAME [--out DIR] [--top-k 10]``

Writes, for one tuning study: ``summary.md`` (protocol, trial counts, best trial beside the
config's values and the thesis's Table 2, top-k trials, the command to retrain the best),
``summary.json``, and the PNGs ``history.png`` (optimization history), ``importances.png``
(parameter importances; Optuna's default PED-ANOVA evaluator), ``rho_steps.png`` (ρ against
mean episode length, coloured by score) — all with ``optuna.visualization.matplotlib`` or
plain matplotlib, written atomically.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import tempfile
import warnings
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import optuna  # noqa: E402
import pandas as pd  # noqa: E402
from optuna.trial import TrialState  # noqa: E402

from sb3_essgg.arguments import count  # noqa: E402
from sb3_essgg.scripts import run_command  # noqa: E402
from sb3_essgg.tuning.manager import DEFAULTS_ATTR, PROTOCOL_ATTR  # noqa: E402
from sb3_essgg.tuning.storage import open_study_storage, redact  # noqa: E402
from sb3_essgg.zoo.thesis import STEP_PENALTY  # noqa: E402

ATTRS = ("node_recall", "mean_steps", "length_factor", "wall_s")


def table_2_agent(algo: str, sequence_model: str | None) -> str:
    """The Table 2 column for a study: REINFORCE or A2C × LSTM / Transformer (the SB3 agents
    a2c, ppo, ppo_lstm take A2C-LSTM's values in this project's configs)."""
    family = "REINFORCE" if algo == "reinforce" else "A2C"
    return f"{family}-{'Transformer' if sequence_model == 'transformer' else 'LSTM'}"


#: Thesis Table 2 per agent (β_val, β_ent only for A2C).
TABLE_2: dict[str, dict[str, float]] = {
    table_2_agent(algo, seq): {"step_penalty": rho, **({"vf_coef": 1.0, "ent_coef": 0.03}
                                                       if algo == "recurrent_a2c" else {})}
    for (algo, seq), rho in STEP_PENALTY.items()}


def markdown_table(df: pd.DataFrame) -> str:
    """A GitHub markdown table of ``df`` (floats with 4 significant digits)."""
    def cell(v: Any) -> str:
        if isinstance(v, float):
            return "—" if math.isnan(v) else f"{v:.4g}"
        return str(v)
    rows = [list(df.columns), ["---"] * len(df.columns),
            *([cell(v) for v in row] for row in df.itertuples(index=False))]
    return "\n".join("| " + " | ".join(map(str, r)) + " |" for r in rows)


def _atomic_write_text(path: Path, text: str) -> None:
    with tempfile.NamedTemporaryFile("w", dir=path.parent, suffix=".tmp", delete=False) as f:
        f.write(text)
    os.replace(f.name, path)


def _save(fig: plt.Figure, path: Path) -> None:
    with tempfile.NamedTemporaryFile(dir=path.parent, suffix=".png", delete=False) as f:
        fig.savefig(f, format="png", dpi=120, bbox_inches="tight")
    os.replace(f.name, path)
    plt.close(fig)


def trials_frame(study: optuna.Study) -> pd.DataFrame:
    """One row per trial: number, state, value, params, the tuning user attrs."""
    rows = []
    for t in study.trials:
        rows.append({"number": t.number, "state": t.state.name, "value": t.value,
                     **{k: v for k, v in t.params.items()},
                     **{k: t.user_attrs.get(k) for k in ATTRS},
                     "retry_of": t.system_attrs.get("failed_trial"),
                     "config_defaults": bool(t.user_attrs.get("config_defaults"))})
    return pd.DataFrame(rows)


def plot_rho_steps(df: pd.DataFrame, protocol: dict[str, Any], table_rho: float | None,
                   path: Path) -> bool:
    """ρ vs mean steps scatter (complete trials coloured by score, pruned as crosses)."""
    if "step_penalty" not in df or df["mean_steps"].isna().all():
        return False
    fig, ax = plt.subplots(figsize=(6, 4))
    done = df[(df.state == "COMPLETE") & df.mean_steps.notna()]
    other = df[(df.state != "COMPLETE") & df.mean_steps.notna()]
    sc = ax.scatter(done.step_penalty, done.mean_steps, c=done.value, cmap="viridis",
                    label="complete")
    if len(done):
        fig.colorbar(sc, ax=ax, label="objective (Node Recall × f)")
    if len(other):
        ax.scatter(other.step_penalty, other.mean_steps, marker="x", c="grey", label="pruned")
    target = protocol.get("target_steps", 25.0)
    ax.axhline(target, ls="--", c="k", lw=0.8, label=f"target {target:g} steps")
    ax.axhline(target + protocol.get("length_window", 5.0), ls=":", c="k", lw=0.8,
               label="f = floor")
    if table_rho is not None:
        ax.axvline(table_rho, c="r", lw=0.8, label=f"Table 2 ρ = {table_rho:g}")
    if protocol.get("step_penalty") == "coarse":
        ax.set_xscale("log")
    ax.set_xlabel("step penalty ρ")
    ax.set_ylabel("mean episode length (eval, steps)")
    ax.legend(fontsize=7)
    _save(fig, path)
    return True


def _optuna_plot(kind: str, study: optuna.Study, path: Path) -> str | None:
    """Draw an optuna.visualization.matplotlib plot; the reason when it cannot be drawn."""
    from optuna.visualization import matplotlib as ovm

    fn = {"history": ovm.plot_optimization_history, "importances": ovm.plot_param_importances}
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
            ax = fn[kind](study)
    except (ValueError, RuntimeError, ZeroDivisionError) as e:
        return f"{kind} not drawn: {e}"
    _save(ax.figure, path)
    return None


def report(storage: str, study_name: str, out: Path, top_k: int = 10) -> dict[str, Any]:
    """Write the report files into ``out``; returns the summary (also ``summary.json``)."""
    names = optuna.get_all_study_names(storage=open_study_storage(storage))
    if study_name not in names:
        raise ValueError(f"--study-name {study_name!r}: not in {redact(storage)}; studies there: "
                         f"{names}")
    study = optuna.load_study(study_name=study_name, storage=open_study_storage(storage))
    out.mkdir(parents=True, exist_ok=True)
    protocol = study.user_attrs.get(PROTOCOL_ATTR, {})
    defaults = study.user_attrs.get(DEFAULTS_ATTR, {})
    agent = table_2_agent(protocol.get("algo", ""), defaults.get("sequence_model"))
    df = trials_frame(study)
    counts = {s.name: int((df.state == s.name).sum()) if len(df) else 0 for s in TrialState}
    done = df[df.state == "COMPLETE"].sort_values("value", ascending=False) if len(df) else df
    params = [c for c in ("step_penalty", "vf_coef", "ent_coef", "learning_rate")
              if c in df.columns]
    best = done.iloc[0].to_dict() if len(done) else None
    base = done[done.config_defaults] if len(done) else done
    baseline = base.iloc[0].to_dict() if len(base) else None
    summary: dict[str, Any] = {"study": study_name, "storage": redact(storage),
                               "protocol": protocol, "table_2_agent": agent, "counts": counts,
                               "best": best, "baseline": baseline,
                               "config_defaults": defaults}
    notes = []
    for kind in ("history", "importances"):
        note = _optuna_plot(kind, study, out / f"{kind}.png")
        if note:
            notes.append(note)
    table_rho = TABLE_2[agent]["step_penalty"]
    if not plot_rho_steps(df, protocol, table_rho, out / "rho_steps.png"):
        notes.append("rho_steps not drawn: no trial with step_penalty and mean_steps")

    md = [f"# Tuning study `{study_name}`", "",
          f"Storage `{redact(storage)}`; trials: "
          + ", ".join(f"{n} {k.lower()}" for k, n in counts.items() if n) + ".", "",
          "Protocol: " + ", ".join(f"{k}={v}" for k, v in protocol.items()), ""]
    if best is not None:
        rows = [{"param": p, "best": best.get(p), "config": defaults.get(p),
                 f"Table 2 ({agent})": TABLE_2[agent].get(p, "—")} for p in params]
        md += [f"## Best trial {int(best['number'])}: objective {best['value']:.4f}", "",
               f"Node Recall {best['node_recall']:.3f}, mean steps {best['mean_steps']:.2f}, "
               f"length factor {best['length_factor']:.3f}, wall {best['wall_s']} s.", "",
               markdown_table(pd.DataFrame(rows)), "",
               *([f"The config's own values (`--enqueue-defaults`, trial "
                  f"{int(baseline['number'])}, same protocol and seeds): objective "
                  f"{baseline['value']:.4f}, Node Recall {baseline['node_recall']:.3f}, mean "
                  f"steps {baseline['mean_steps']:.2f}, rank "
                  f"{int((done.value > baseline['value']).sum()) + 1} of {len(done)}.", ""]
                 if baseline is not None else []),
               f"Retrain it: `python train.py --algo {protocol.get('algo', 'A')} --env "
               f"ESSGG-v0 --conf-file hyperparams/{protocol.get('config', 'CONFIG')} --storage "
               f"{redact(storage)} --study-name {study_name} --trial-id {int(best['number'])}`.",
               "",
               f"## Top {min(top_k, len(done))} complete trials", "",
               markdown_table(done[["number", "value", *params, *ATTRS]].head(top_k)), ""]
    else:
        md += ["No complete trial yet.", ""]
    md += ["## Plots", "", *(f"![{p}]({p}.png)" for p in ("history", "importances", "rho_steps")
                             if (out / f"{p}.png").exists()), "", *(f"- {n}" for n in notes)]
    summary["notes"] = notes
    _atomic_write_text(out / "summary.md", "\n".join(md) + "\n")
    _atomic_write_text(out / "summary.json", json.dumps(summary, indent=2, default=str))
    return summary


def main(argv: list[str] | None = None) -> dict[str, Any]:
    p = argparse.ArgumentParser(prog="python -m sb3_essgg.tuning.report",
                                description=__doc__.split("\n\n")[1])
    p.add_argument("--storage", required=True, help="sqlite:///PATH, a PostgreSQL URL or .log")
    p.add_argument("--study-name", required=True)
    p.add_argument("--out", type=Path, default=None,
                   help="folder (default: logs/optuna/report_<study-name>)")
    p.add_argument("--top-k", type=count, default=10)
    args = p.parse_args(argv)
    out = args.out or Path("logs/optuna") / f"report_{args.study_name}"
    summary = report(args.storage, args.study_name, out, args.top_k)
    print(f"wrote {out}/summary.md ({sum(summary['counts'].values())} trials)")
    return summary


if __name__ == "__main__":
    run_command(main)
