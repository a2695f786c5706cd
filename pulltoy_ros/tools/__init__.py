"""Tools on top of the core and the nodes: the ``pulltoy`` CLI, experiments, bring-up, bags."""
