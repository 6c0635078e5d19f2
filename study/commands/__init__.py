"""The study subcommands of ``surfstudy``: init, plan, status, export and analyze of a study
directory; each module holds ``add_arguments(parser)`` and ``run(args) -> int``."""
