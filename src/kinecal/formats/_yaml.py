"""The YAML dumper of kinecal's files: floats as ``repr`` (round trip), inf as ``.inf``,
flat lists in flow style."""


import yaml


class _Dumper(yaml.SafeDumper):
    pass
