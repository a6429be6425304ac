"""The shipped default model on the held-out set of docs/accuracy.md: it beats every classical
method on S0 PSNR and on DoLP-masked AoLP MAE and meets the project's bar (issue 5: >= bicubic
+ 1 dB S0 PSNR, <= 0.6 x bilinear's DoLP-masked AoLP MAE), and the table in docs/accuracy.md is
what the code measures now (so a change to a demosaicer or to the model that leaves the document
stale fails here). About a minute on two cores: the set, four classical methods and the model
over 32 images of 256x256."""
import re
import tempfile
import unittest
from pathlib import Path

from training import engine_cli, evaluate, sources

REPO = Path(__file__).resolve().parents[2]
ACCURACY_DOC = REPO / "docs" / "accuracy.md"
ROW = re.compile(r"^\| (?P<label>[^|]+?) \| (?P<cells>.+) \|$")
# The table's columns: the summary's key, the factor the document shows it with, and half a
# unit of the document's last digit (with a little for float summation order).
COLUMNS = (("s0_psnr_db", 1, 0.0051), ("s0_mae_x1e3", 1, 0.0051), ("aolp_mae_deg_masked", 1, 0.0051),
           ("aolp_mae_deg", 1, 0.0051), ("dolp_mae", 1e3, 0.051), ("valid_fraction", 100, 0.051),
           ("sigma_coverage", 100, 0.051))


def documented_rows(text):
    """{label: (the mean or the percentage of each column)} of the table in docs/accuracy.md."""
    rows = {}
    for line in text.splitlines():
        m = ROW.match(line)
        if not m or " ± " not in line:
            continue
        cells = [c.strip() for c in m.group("cells").split("|")]
        rows[m.group("label")] = tuple(float(c.split(" ± ")[0].rstrip("%")) for c in cells)
    return rows


def documented_photos(text):
    m = re.search(r"Photos \(held out from training[^:]*\): (.+)\.\n", text)
    return [p.strip() for p in m.group(1).split(",")] if m else []


@unittest.skipUnless(engine_cli.available(),
                     "polarctl not found at %s: build it or set POLAR_BUILD_DIR" % engine_cli.polarctl_path())
class DefaultModel(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        if not sources.photo_paths("held_out"):
            raise unittest.SkipTest("the held-out photos are not installed (Debian mate-backgrounds, "
                                    "lomiri-wallpapers: scripts/bootstrap.sh installs them)")
        if not evaluate.DEFAULT_MODEL.is_file():
            raise unittest.SkipTest("%s is absent (a git-lfs pointer or a partial checkout?)" % evaluate.DEFAULT_MODEL)
        cls.tmp = tempfile.TemporaryDirectory(prefix="polar-default-model-")
        set_dir = Path(cls.tmp.name) / "set"
        cls.rows, _ = evaluate.run(set_dir, None, include_default=True, keras_dir=None, threads=2, log=lambda s: None)
        cls.index = evaluate.make_eval_set(set_dir)

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def test_beats_every_classical_method_and_meets_the_bar(self):
        by = dict(self.rows)
        model = by[evaluate.DEFAULT_MODEL_LABEL]
        for method in [label for label, _ in self.rows if not label.startswith("PFADN")]:
            for column in ("s0_psnr_db", "aolp_mae_deg_masked"):
                better = (model[column][0] > by[method][column][0]) == (column == "s0_psnr_db")
                self.assertTrue(better, "%s: default model %.3f, %s %.3f" % (column, model[column][0], method,
                                                                             by[method][column][0]))
        gain, ratio, passed = evaluate.acceptance(self.rows)
        self.assertGreaterEqual(gain, 1.0, "S0 PSNR %+.2f dB over bicubic (the bar: >= +1 dB)" % gain)
        self.assertLessEqual(ratio, 0.6, "masked AoLP MAE %.4f x bilinear's (the bar: <= 0.6)" % ratio)
        self.assertTrue(passed)

    def test_docs_accuracy_md_is_what_the_code_measures(self):
        text = ACCURACY_DOC.read_text()
        if documented_photos(text) != self.index["photos"]:
            self.skipTest("docs/accuracy.md was measured with the held-out photos %s; this machine has %s"
                          % (documented_photos(text), self.index["photos"]))
        documented = documented_rows(text)
        for label, measured in self.rows:
            self.assertIn(label, documented, "docs/accuracy.md has no row for %r: regenerate it" % label)
            self.assertEqual(len(documented[label]), len(COLUMNS), "docs/accuracy.md's %r: regenerate it" % label)
            for (column, factor, tolerance), doc_value in zip(COLUMNS, documented[label]):
                value = measured[column]
                value = factor * (value[0] if isinstance(value, tuple) else value)
                self.assertAlmostEqual(value, doc_value, delta=tolerance,
                                       msg="%s, %s: measured %.4f, docs/accuracy.md says %.2f: regenerate it "
                                           "(its first lines give the command)" % (label, column, value, doc_value))


if __name__ == "__main__":
    unittest.main()
