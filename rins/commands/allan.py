"""``rins allan INPUT [--channel measured|true|error] [--layout L] [--set KEY=VALUE ...]
[--duration TIME] [-o FIGURE.png] [--json]``: the overlapping Allan deviation, its
intervals and the fitted terms (``rins.sensors.allan``, docs/sensors.md) of

* a scenario (YAML): its IMU at rest, simulated (``--set``, ``--duration``);
* a rins dataset with /imu (by its format attribute): the measured increments, or
  ``--channel true`` the error-free ones, ``--channel error`` measured - true;
* any record ``rins mechanize`` reads (``rins.io.imu_record.read_record``; ``--layout``
  passed on as given).

What INPUT is comes from its content (HDF5 signature and format attribute, a YAML
mapping), never from its name. Exit 0; 2 (one line) for bad input; 1 for a failed write
of the figure.
"""
import json
from pathlib import Path

from . import base


def add_arguments(p):
    p.add_argument("scenario", metavar="INPUT",
                   help="scenario YAML, rins dataset with /imu, or a recorded IMU stream")
    base.add_set_arg(p)
    p.add_argument("-o", "--output", help="figure (PNG) of the Allan deviation per channel")
    p.add_argument("--force", action="store_true", help="overwrite an existing figure")
    base.add_json_arg(p)
    base.add_quiet_arg(p, "no report (the figure and --json still written)")
    p.add_argument("--duration", default=None, metavar="TIME",
                   help="length of a scenario's stationary record (default: its duration)")
    p.add_argument("--channel", default=None, metavar="NAME",
                   help="of a rins dataset's /imu: measured (default), true or error")
    p.add_argument("--layout", default=None,
                   help="a record's layout, as rins mechanize takes it (default: detected)")
    base.add_budget_args(p)


def input_kind(path, layout=None):
    """'scenario', 'dataset' or 'record', from the content of ``path``."""
    from ..sensors.allan import InputError
    p = Path(path)
    if p.is_dir():
        return "record"
    if not p.exists():
        raise InputError(path, "an existing file or folder (no such file)")
    if not p.is_file():
        raise InputError(path, "a regular file or a folder")
    import h5py
    if h5py.is_hdf5(p):
        from ..io.hdf5 import HDF5FormatError, open_hdf5
        try:
            with open_hdf5(p) as h:
                return "dataset" if h.attr("/", "format", required=False) is not None \
                    else "record"
        except HDF5FormatError as e:
            raise InputError(path, f"a readable HDF5 file ({e})") from None
    with open(p, "rb") as f:
        head = f.read(1 << 16)
    try:
        head.decode("utf-8")
    except UnicodeDecodeError as e:
        if e.start < len(head) - 4:         # not a character cut at the end of the block
            raise InputError(path, "a scenario (YAML), a rins dataset (HDF5) "
                                "or an IMU record (CSV, HDF5, a gnss-ins-sim or PSINS "
                                "folder); it is binary and not HDF5") from None
    import yaml
    try:
        raw = yaml.safe_load(p.read_text(encoding="utf-8", errors="replace"))
    except yaml.YAMLError:
        return "record"
    return "scenario" if isinstance(raw, dict) else "record"


def main(args):
    from ..config.units import parse_quantity
    from ..exceptions import ScenarioError, short_repr
    from ..sensors import allan
    from . import resources

    def bad(opt, value, expected):
        return base.UsageError(f"{opt}: got {short_repr(value)}, expected {expected}")
    kind = input_kind(args.scenario, args.layout)
    if args.channel is not None:
        if args.channel not in allan.CHANNELS:
            raise bad("--channel", args.channel, f"one of {', '.join(allan.CHANNELS)}")
        if kind != "dataset":
            raise bad("--channel", args.channel,
                      f"a rins dataset as INPUT; '{args.scenario}' is a {kind}")
    if kind != "scenario":
        for opt, given in (("--set", args.overrides), ("--duration", args.duration)):
            if given:
                raise bad(opt, given if isinstance(given, str) else given[0],
                          f"a scenario as INPUT ('{args.scenario}' is a {kind}, analysed "
                          "whole)")
    if args.layout is not None and (kind == "scenario" or
                                    (kind == "dataset" and args.layout != "rins")):
        raise bad("--layout", args.layout,
                  f"a record as INPUT; '{args.scenario}' is a {kind}")
    out = missing = None
    if args.output is not None:
        out, missing = base.output_path(args.output, force=args.force, suffixes=(".png",),
                                        inputs=[("input", args.scenario)],
                                        what="a PNG file path")
    if kind == "scenario":
        sc = base.scenario(args)
        duration = sc.duration
        if args.duration is not None:
            duration = parse_quantity(args.duration, "time", "--duration")
            if not duration * sc.imu_rate >= allan.MIN_SAMPLES:
                raise ScenarioError("--duration", args.duration, f"a record of at least "
                                    f"{allan.MIN_SAMPLES} samples "
                                    f"({allan.MIN_SAMPLES / sc.imu_rate:g} s at "
                                    f"{sc.imu_rate:g} Hz)")
        base.check_budget(resources.estimate_allan(sc, duration), out, args, "shorten --duration")
        src = allan.scenario_source(sc, duration)
    elif kind == "dataset":
        src = allan.dataset_source(args.scenario, args.channel or "measured")
        base.check_budget(resources.estimate_allan_record(src.n, read=True), out, args,
                          "analyse a shorter record")
    else:
        from ..io.imu_record import LAYOUTS, read_record
        from ..sensors.allan import InputError
        try:
            rec = read_record(args.scenario, args.layout)
        except ScenarioError:
            raise
        except ValueError:
            raise bad("--layout", args.layout,
                      f"a record layout ({', '.join(LAYOUTS[1:])} or a layout file)") from None
        except OSError as e:                # reading the input, not writing: bad input
            raise InputError(args.scenario, f"a readable record ({e.strerror or e})") from None
        src = allan.record_source(rec)
        held = rec.dtheta.nbytes + rec.dv.nbytes
        base.check_budget(resources.estimate_allan_record(src.n, held=held), out, args,
                          "analyse a shorter record")
    with src:
        result = allan.analyse(src)
    fits = allan.fit(result)
    rep = allan.report(result, fits)
    if out is not None:
        base.make_folders(missing)
        try:
            with base.atomic_file(out) as tmp:
                allan.plot(result, tmp, fits)
        except OSError as exc:
            base.remove_folders(missing)
            return base.write_failed(out, exc)
    if args.json:
        print(json.dumps(rep, indent=1))
    elif not args.quiet:
        print(allan.format_report(rep))
        if out is not None:
            print(f"wrote {out}")
    return base.EXIT_OK
