"""The stage library: one module per topology, each exporting ``TOPOLOGY``."""

from __future__ import annotations

from importlib import import_module

_MODULES = (
    "inverting_lead",
    "lossy_integrator",
    "rl_compensation",
    "summing_difference",
    "input_subtractor",
    "inner_summer",
    "gain_offset",
    "differentiator",
    "hysteresis",
    "sallen_key",
    "bandpass",
    "rc_lowpass",
    "shelf_lowpass",
    "reference_divider",
)


class _Registry(dict):
    def _load(self):
        if not super().__len__():
            for m in _MODULES:
                try:
                    t = import_module(f"{__name__}.{m}").TOPOLOGY
                except ModuleNotFoundError:
                    continue
                super().__setitem__(t.name, t)

    def __getitem__(self, key):
        self._load()
        return super().__getitem__(key)

    def __iter__(self):
        self._load()
        return super().__iter__()

    def __len__(self):
        self._load()
        return super().__len__()

    def __contains__(self, key):
        self._load()
        return super().__contains__(key)

    def items(self):
        self._load()
        return super().items()

    def keys(self):
        self._load()
        return super().keys()


#: the registered topology names (without importing the modules)
TOPOLOGY_NAMES = (
    "inverting_lead",
    "lossy_integrator",
    "rl_compensation",
    "summing_difference",
    "input_subtractor",
    "inner_summer",
    "gain_offset",
    "differentiator",
    "hysteresis_comparator",
    "sallen_key_lowpass",
    "bandpass_gain",
    "rc_lowpass",
    "shelf_lowpass",
    "reference_divider",
)

#: topology name -> Topology (modules imported on first use)
TOPOLOGIES = _Registry()
NAMES = _MODULES
