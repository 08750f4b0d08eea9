"""Layer capacities computed in a short-lived child process.

``concreteproperties`` brings ``sectionproperties`` and, through it, numba: about 90 MB and two
seconds of imports. A statistics worker (and later the report's figures, in the same worker
processes) would carry them to the end for four numbers per bridge, so the capacities are
computed in a child Python process that exits at once: the worker's memory does not grow, and
the child's stays below the workers' peak. The statistics start one child for the depths the
config names (:func:`config_layers`) before they look at the store, and hand its capacities to
every worker; a worker starts its own only for a depth drawn at random.

Run as ``python -m campaign.stats.layer_process``: JSON list of
:class:`~campaign.physics.moments.capacity.LayerSection` fields on stdin, JSON list of capacities
(kN m/m) on stdout.
"""

from __future__ import annotations

import dataclasses
import json
import os
import subprocess
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from campaign.errors import ReportError
from campaign.physics.moments.capacity import (
    LayerSection,
    layer_moment,
    layer_problem,
    layer_sections,
)
from campaign.physics.params import PlateParams
from campaign.store.layout import META

PACKAGE_ROOT = Path(__file__).resolve().parents[2]
"""The directory holding this ``campaign`` package (put first on the child's path)."""


def layer_moments(sections: Sequence[LayerSection]) -> list[float]:
    """:func:`~campaign.physics.moments.capacity.layer_moment` of every section, in one child
    process.

    Raises
    ------
    ReportError
        The child failed (its last line of error output).
    """
    values = PendingLayers(sections).result()
    return [values[s] for s in sections]


class PendingLayers:
    """The capacities of ``sections`` being computed in a child process started at once; the
    caller goes on with other work and takes them with :meth:`result`.

    Parameters
    ----------
    sections : sequence of LayerSection
    """

    def __init__(self, sections: Sequence[LayerSection]):
        self.sections = list(dict.fromkeys(sections))
        self._child: subprocess.Popen | None = None
        if not self.sections:
            return
        env = {**os.environ,
               "PYTHONPATH": os.pathsep.join(filter(None, (str(PACKAGE_ROOT),
                                                          os.environ.get("PYTHONPATH"))))}
        self._child = subprocess.Popen(
            [sys.executable, "-m", "campaign.stats.layer_process"], stdin=subprocess.PIPE,
            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
        # the sections go to the child at once (a few hundred bytes: the pipe takes them), so
        # that it imports the capacity library and computes while the caller goes on
        self._child.stdin.write(json.dumps([dataclasses.asdict(s) for s in self.sections]))
        self._child.stdin.close()
        self._child.stdin = None  # written and closed: communicate() only reads
        self._values: dict[LayerSection, float] | None = None

    def result(self) -> dict[LayerSection, float]:
        """Each section's capacity (kN m/m), once the child has finished.

        Raises
        ------
        ReportError
            The child failed (its last line of error output).
        """
        if self._child is None:
            return {}
        if self._values is None:
            out, err = self._child.communicate()
            if self._child.returncode != 0:
                last = (err.strip().splitlines() or ["no output"])[-1]
                raise ReportError(f"assessment.capacity.reinforcement: the capacity could not "
                                  f"be computed ({last})")
            self._values = dict(zip(self.sections, (float(v) for v in json.loads(out)),
                                    strict=True))
        return self._values

    def cancel(self) -> None:
        """Stop the child (its capacities are not needed)."""
        if self._child is not None and self._child.poll() is None:
            self._child.kill()
            self._child.communicate()


_PREFETCHED: dict[str, PendingLayers] = {}
"""Children started by :func:`prefetch_layers`, by their config's JSON text."""


def prefetch_layers(store: str | os.PathLike[str]) -> None:
    """Start the layer capacities of a store's config (:func:`config_layers`) now, for the
    statistics to take later: a command calls it before its own imports, which then run beside
    the child. Nothing for a store whose config cannot be read (the command says why)."""
    try:
        config = json.loads((Path(store) / META).read_text(encoding="utf-8"))["config"]
        pending = _started(config)
    except (OSError, ValueError, KeyError, TypeError):
        return
    _PREFETCHED[json.dumps(config, sort_keys=True)] = pending


def cancel_prefetched() -> None:
    """Stop the children of :func:`prefetch_layers` the statistics did not take."""
    while _PREFETCHED:
        _PREFETCHED.popitem()[1].cancel()


def config_layers(config: dict[str, Any]) -> PendingLayers:
    """The layer capacities a config's ``assessment`` block asks for on the plate depths the
    config names (its ``bridge.depth`` and a sweep of it), computed in a child process (the one
    :func:`prefetch_layers` started, if any); none for given moments, a beam, or a block the
    capacities cannot take (the statistics name the problem). A random depth's layers are
    computed where the statistics meet them."""
    pending = _PREFETCHED.pop(json.dumps(config, sort_keys=True), None)
    return pending if pending is not None else _started(config)


def _started(config: dict[str, Any]) -> PendingLayers:
    """:func:`config_layers`'s child, started now."""
    from campaign.config.assessment_block import parse_assessment

    block = parse_assessment(config.get("assessment"))
    bridge = config.get("bridge", {})
    r = None if block is None else block.capacity.reinforcement
    if r is None or bridge.get("type", "plate") != "plate":
        return PendingLayers([])
    swept = (config.get("grid") or {}).get("bridge.depth") or []
    depths = [d for d in [bridge.get("depth", PlateParams().depth), *swept]
              if isinstance(d, int | float) and layer_problem(r, d) is None]
    return PendingLayers([s for d in depths for s in layer_sections(r, d).values()])


def _main() -> None:
    """The child: sections in, capacities out."""
    sections = [LayerSection(**fields) for fields in json.load(sys.stdin)]
    json.dump([layer_moment(s) for s in sections], sys.stdout)


if __name__ == "__main__":
    _main()
