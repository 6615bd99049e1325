"""One model of a test and its verdict (analysis.verdict), its two formatters, and the catalog's facts the plots
read (analysis.catalog): exact strings and orders, no renderer needed."""
import os
import sys
import unittest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from synthetic import ROOT  # noqa: E402

sys.path.insert(0, ROOT)


def judged(kind, verdict, p, p_adjusted, notes=()):
    from analysis.verdict import Estimate, Test
    t = Test("box", "*", {"test": kind}, f"box: a {kind} b", p, "MSE ratio 0.5 [0.4, 0.6], 20 pairs", list(notes),
             estimate=Estimate("MSE ratio", 0.5, 0.4, 0.6), arms=("a", "b"))
    t.verdict, t.p_adjusted, t.status = verdict, p_adjusted, "confirmatory"
    return t


class VerdictTest(unittest.TestCase):
    def test_a_test_is_judged_in_place_and_formatted_from_the_same_object(self):
        from analysis.verdict import markdown_table, text_lines
        beats = judged("beats", "holds", 0.00012, 0.00048, ["detectable: a 10% shift"])
        null = judged("unbiased", "FAILED", 0.001, 0.004)
        self.assertTrue(beats.holds)
        self.assertFalse(null.holds)
        self.assertEqual(beats.kind, "beats")
        self.assertEqual(text_lines(beats), [
            "  holds         [confirmatory] box: a beats b: MSE ratio 0.5 [0.4, 0.6], 20 pairs; p = 0.00012,"
            " Holm-adjusted 0.00048", "      detectable: a 10% shift"])
        # An unbiasedness null is Bonferroni-adjusted, not Holm.
        self.assertIn("Bonferroni-adjusted 0.004", text_lines(null)[0])
        self.assertEqual(markdown_table([beats, null], "summary").splitlines(), [
            "| verdict | family | expectation | effect | p | adjusted p |", "|---|---|---|---|---|---|",
            "| holds | confirmatory | box: a beats b | MSE ratio 0.5 [0.4, 0.6], 20 pairs | 0.00012 | 0.00048 |",
            "| FAILED | confirmatory | box: a unbiased b | MSE ratio 0.5 [0.4, 0.6], 20 pairs | 0.001 | 0.004 |",
            "", "summary"])

    def test_notes_and_arms_are_the_tests_own(self):
        from analysis.verdict import Test
        shared = ["a note"]
        t = Test("box", "*", {"test": "beats"}, "claim", 0.5, "effect", shared, arms=["a", "b"])
        t.notes.append("another")
        self.assertEqual(shared, ["a note"])
        self.assertEqual(t.arms, ("a", "b"))


class CatalogTest(unittest.TestCase):
    FACTS = {"algorithms": [{"name": n, "rung": r} for n, r in
                            [("bdpt", 0), ("guided", 0), ("v0", 1), ("v0.5", 2), ("v0.75", 3), ("v1.0", 4),
                             ("v1.0m", 5), ("v1.1", 6)]],
             "samplers": [{"name": "independent"}, {"name": "sobol"}, {"name": "stratified"}],
             "defaults": {"sampler": "independent", "efficiency_baseline": "v0.75"}}

    def test_the_ladder_comes_first_in_its_order_then_the_others_by_name(self):
        from analysis.catalog import Catalog
        c = Catalog({"catalog": self.FACTS})
        self.assertEqual(c.ladder_order(["v1.1", "guided", "v0.75", "bdpt", "v0", "v1.0m"]),
                         ["v0", "v0.75", "v1.0m", "v1.1", "bdpt", "guided"])
        self.assertEqual(c.sampler_names(), ["independent", "sobol", "stratified"])
        self.assertEqual(c.fact("defaults", "efficiency_baseline"), "v0.75")

    def test_the_plots_styles_follow_the_catalogs_samplers(self):
        from analysis import plot

        class Res:
            manifest = {"catalog": self.FACTS}

            def sampler_of(self, scene, label):
                return label
        # The styles the plots drew before the catalog gave them (independent -, sobol :, stratified --).
        self.assertEqual([plot.linestyle(Res(), "s", x) for x in ("independent", "sobol", "stratified", "new")],
                         ["-", ":", "--", "-."])


if __name__ == "__main__":
    unittest.main()
