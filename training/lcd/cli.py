"""The `python3 -m training lcd-*` commands. Each module named here defines
`add_arguments(parser)` and `run(args)`. Only the module of the command being run is imported,
so `python3 -m training train` does not load OpenCV's aruco module or the acquisition code."""
import importlib

COMMANDS = (
    ("lcd-acquire", "training.lcd.acquire",
     "show board/image/black on a screen, capture each through polard, for K poses -> SESSION"),
    ("lcd-truth", "training.lcd.ground_truth",
     "ground truth (homography, alpha, S0, AoLP, masks) from a SESSION -> training pairs + report"),
    ("lcd-evaluate", "training.lcd.evaluate",
     "accuracy before/after fine-tuning on the held-out poses of a session's pairs"),
)


def add_commands(sub, command):
    """Adds every lcd-* command to `sub`; `command` (argv[0]) gets its full arguments."""
    for name, module, help_text in COMMANDS:
        p = sub.add_parser(name, help=help_text, description=help_text)
        if name == command:
            m = importlib.import_module(module)
            m.add_arguments(p)
            p.set_defaults(func=m.run)
