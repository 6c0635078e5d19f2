"""The study subcommands of ``surfstudy``: init, plan, status, export, analyze, simulate and
resume of a study directory; each module holds ``add_arguments(parser)`` and ``run(args) -> int``."""
