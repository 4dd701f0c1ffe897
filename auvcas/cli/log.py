"""``auvcas log``: turn a simulated trajectory into a flight log with seeded sensor noise."""

from __future__ import annotations

import argparse
from pathlib import Path

from auvcas.cli._common import positive, whole_number

HELP = "make a flight log (CSV + sigma sidecar) from a simulated trajectory, with sensor noise"

_OUTPUTS = ("w", "q", "theta", "z")


def _noise(text: str) -> dict[str, float] | None:
    """``cited`` (None: the cited defaults), ``none`` (all 0) or ``z=0.002,theta=0.0035``."""
    text = text.strip()
    if text == "cited":
        return None
    if text == "none":
        return dict.fromkeys(_OUTPUTS, 0.0)
    out: dict[str, float] = {}
    for item in text.split(","):
        key, sep, value = item.partition("=")
        key = key.strip()
        try:
            sigma = float(value)
        except ValueError:
            sigma = float("nan")
        if not sep or key not in _OUTPUTS or not sigma >= 0 or sigma == float("inf"):
            raise argparse.ArgumentTypeError(
                f"expected 'cited', 'none' or channel=sigma pairs (channels "
                f"{', '.join(_OUTPUTS)}, sigma >= 0 in SI), got {item.strip()!r}"
            )
        out[key] = sigma
    return out


def _channels(text: str) -> tuple[str, ...]:
    names = tuple(c.strip() for c in text.split(",") if c.strip())
    bad = [c for c in names if c not in _OUTPUTS]
    if bad or not names or len(set(names)) != len(names):
        raise argparse.ArgumentTypeError(
            f"expected distinct channels among {', '.join(_OUTPUTS)}, got {text!r}"
        )
    return tuple(c for c in _OUTPUTS if c in names)


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``log`` sub-command to ``sub``."""
    p = sub.add_parser(
        "log",
        help=HELP,
        description=(
            "Read DIR/trajectory.csv of 'auvcas simulate --out DIR', keep the rows on the "
            "sensor grid (--rate), keep the measured channels (--channels) and add seeded "
            "white noise (--noise; default: the cited sensor sigmas of docs/sensor-noise.md: "
            "w 0.01 m/s, q 3.9e-4 rad/s, theta 3.5e-3 rad, z 2.0e-3 m). Writes FILE.csv "
            "(t, channels, delta, U; SI) and the sidecar FILE.toml with the sigmas, the "
            "input of 'auvcas identify --log FILE.csv'. The stern angle and speed stay "
            "exact: they are the model's inputs."
        ),
    )
    p.add_argument(
        "--from-trajectory", type=Path, required=True, metavar="DIR",
        help="folder holding trajectory.csv (auvcas simulate --out DIR), or the CSV itself",
    )  # fmt: skip
    p.add_argument(
        "--noise", type=_noise, default=None, metavar="cited|none|CH=SIGMA,...",
        help="sensor noise: 'cited' (default), 'none', or per-channel sigmas in SI, e.g. "
        "z=0.002,theta=0.0035 (unlisted channels keep the cited value)",
    )  # fmt: skip
    p.add_argument(
        "--rate", type=positive, default=10.0, metavar="HZ",
        help="sensor rate [Hz], default 10; its period must be a multiple of the run's dt",
    )  # fmt: skip
    p.add_argument(
        "--channels", type=_channels, default=_OUTPUTS, metavar="CH,...",
        help="measured channels kept, among w, q, theta, z (default all four)",
    )  # fmt: skip
    p.add_argument("--seed", type=whole_number(0), default=0, help="noise seed (default 0)")
    p.add_argument(
        "--out", type=Path, required=True, metavar="FILE.csv",
        help="log to write; its sigma sidecar goes to FILE.toml",
    )  # fmt: skip
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Run ``auvcas log``."""
    from auvcas.core._io import atomic_write_text
    from auvcas.identify.log import dumps_log
    from auvcas.identify.synthetic import log_from_trajectory

    out: Path = args.out
    if out.suffix.lower() != ".csv":
        raise ValueError(f"--out must name a .csv file, got {str(out)!r}")
    log = log_from_trajectory(
        args.from_trajectory,
        rate=args.rate,
        channels=args.channels,
        sigma=args.noise,
        seed=args.seed,
    )
    csv_text, side = dumps_log(log)
    out.parent.mkdir(parents=True, exist_ok=True)
    noise = ", ".join(f"{c} {log.sigma[c]:.3g}" for c in log.channels)
    side = f"# from {args.from_trajectory}, {args.rate:g} Hz, seed {args.seed}\n" + side
    atomic_write_text(out.with_suffix(".toml"), side)
    atomic_write_text(out, csv_text)
    print(
        f"wrote {out} ({log.n} samples at {args.rate:g} Hz over {log.duration:g} s, "
        f"U {log.U.min():g}-{log.U.max():g} m/s; noise sigma (SI): {noise}) and "
        f"{out.with_suffix('.toml')}"
    )
    return 0
