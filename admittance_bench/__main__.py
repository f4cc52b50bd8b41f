"""``python -m admittance_bench``: the ``admittance-bench`` command."""

from admittance_bench.cli import main

if __name__ == "__main__":
    main()
