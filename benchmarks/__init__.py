"""Benchmarks of the allocators: test sets, a parallel resumable runner, summaries, figures, the CLI.

``cases`` (the data) -> ``runner`` (one row per allocator and case) -> ``summary`` / ``plots``;
``tables`` puts Tables 1-2 of the paper next to our numbers; ``cli`` is ``auv-alloc``.

>>> from benchmarks import cases, runner, summary
>>> paper_faults = cases.build_cases().select(["odin/table-*/*"])
>>> sweep = runner.run(paper_faults, ["linf", "truncate"], jobs=1, progress=False)
>>> summary.summarise(sweep.results)["success_rate"].tolist()[0]
1.0
"""
