"""One model of a test of an expectation and its verdict, and its two formatters.

A Test is made by analysis/expectations.py (what it claims, its p-value, its effect as text and as numbers, its
notes), given its family by the registration, and judged by analysis/check.py (verdict and family-adjusted p).
check.txt prints it with text_lines(), a results README's table with markdown_table(), and the pathlab module
wraps it as pathlab.Verdict: every consumer reads the same object, so that no two can disagree.
"""
from dataclasses import dataclass, field
from typing import Any, List, NamedTuple, Optional, Tuple


class Estimate(NamedTuple):
    """The effect as numbers: the statistic's name, its value and its interval (None, None where there is none)."""
    statistic: str
    value: float
    low: Optional[float] = None
    high: Optional[float] = None


@dataclass(eq=False)
class Test:
    """One test of one expectation on one compared pair, and its verdict once judged.

    scene: the scene (or a group's or the pooled test's description); key: the expectations' key it came
    from ("*" or the scene); what: the claim in words; effect: the effect as text; notes: lines printed under
    it; uninformative: its two arms are the same estimate (it cannot fail); wide: its band or margin is far
    wider than the design resolves (it informs only by failing); arms: the labels it compares."""
    scene: str
    key: str
    expectation: Any
    what: str
    p: float
    effect: str
    notes: List[str] = field(default_factory=list)
    uninformative: bool = False
    estimate: Optional[Estimate] = None
    arms: Tuple[str, ...] = ()
    wide: bool = False
    # Its family: "confirmatory" when registered before the runs, unchanged; else "post hoc".
    status: str = "post hoc"
    # The Test this one repeats (the same test on the same estimates): it counts once, as that one.
    duplicate_of: Optional["Test"] = None
    # (expectation's id, k) of an expectation that holds in at least k scenes: it counts only through its group.
    group: Optional[Tuple[int, int]] = None
    # The judgement: "holds", "FAILED", "uninformative" or "duplicate", and the family-adjusted p-value.
    verdict: str = ""
    p_adjusted: float = float("nan")

    def __post_init__(self):
        self.notes, self.arms = list(self.notes), tuple(self.arms)

    @property
    def kind(self):
        """The expectation's test: "beats", "not_worse", "slope" or "unbiased"."""
        return self.expectation["test"]

    @property
    def holds(self):
        return self.verdict == "holds"


def text_lines(t):
    """A judged Test as check.txt prints it: its verdict line, then its notes indented."""
    adjusted_by = "Bonferroni-adjusted" if t.kind == "unbiased" else "Holm-adjusted"
    return ([f"  {t.verdict:<13} [{t.status}] {t.what}: {t.effect}; p = {t.p:.2g}, {adjusted_by} {t.p_adjusted:.2g}"]
            + [f"      {n}" for n in t.notes])


def markdown_table(tests, summary):
    """Judged Tests as one Markdown table, then the summary line (`pathlab check DIR --markdown`)."""
    lines = ["| verdict | family | expectation | effect | p | adjusted p |", "|---|---|---|---|---|---|"]
    lines += [f"| {t.verdict} | {t.status} | {t.what} | {t.effect} | {t.p:.2g} | {t.p_adjusted:.2g} |"
              for t in tests]
    return "\n".join(lines + ["", summary])
