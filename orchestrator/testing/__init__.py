"""Testing one's own loops: the runs the pytest plugin's fixtures give (:class:`Run`) and the assertions on
them (docs/testing.md). The plugin itself is :mod:`orchestrator.pytest_plugin`; nothing else imports this
package."""
from orchestrator.testing.assertions import assert_no_saturation, assert_settles, assert_tensions_within, assert_tracks
from orchestrator.testing.golden import GoldenWarning
from orchestrator.testing.runs import Run

__all__ = ["GoldenWarning", "Run", "assert_no_saturation", "assert_settles", "assert_tensions_within",
           "assert_tracks"]
