"""The benchmarks' shared machinery (the scripts themselves are in benchmarks/): the
harness every script runs its cases with, and the stress suite's rows and judge, which
tests/stress/ runs too."""
