"""maglev-design: from a magnetic-levitation rig's YAML spec to controllers you can build.

The pipeline is visible in the sub-packages, left to right::

    spec/  ->  model/  ->  synthesis/  ->  discretize  ->  emit/

``cli/`` parses arguments, calls the core and renders; nothing in the core prints or writes files.
"""

__version__ = "0.1.0"
