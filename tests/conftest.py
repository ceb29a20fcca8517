"""Suite-wide test order: the longest files first.

``python -m pytest`` runs one file per xdist worker (``--dist loadfile``) and hands the files
out in collection order. Left in alphabetical order the long study and shear-test files come
last, and one worker ends minutes before the other. Starting with the longest (longest
processing time first) lets both workers end together. Within a file the order is unchanged,
and files not listed keep their order after the listed ones.

Order from ``python -m pytest --durations=60`` (warm numba cache, 2 workers, 17 Dec 2026),
seconds per file: 133, 96, 67, 37, 23, 21, 19, 18, 16, 15, 14, 14, 13, 11, 10, 9.
"""

LONGEST_FIRST = (
    "micro/scenes/test_shear_tests_physics.py",
    "studies/test_pipeline.py",
    "studies/test_shear_studies.py",
    "studies/test_accuracy_cost.py",
    "homogenize/test_yield_locus.py",
    "studies/test_calibration.py",
    "studies/test_cli_errors.py",
    "macro/test_macro_hard_cases.py",
    "micro/scenes/test_preparation.py",
    "studies/test_pipeline_inputs.py",
    "micro/dem/test_height_servo_kernel.py",
    "micro/test_afm.py",
    "studies/test_cohesion_vs_adhesion_study.py",
    "studies/test_yield_locus_study.py",
    "micro/scenes/test_biaxial_walls.py",
    "micro/scenes/test_jenike.py",
)


def pytest_collection_modifyitems(session, config, items):
    rank = {name: k for k, name in enumerate(LONGEST_FIRST)}

    def position(item):
        path = item.nodeid.split("::", 1)[0]
        return rank.get(path.removeprefix("tests/"), len(rank))

    items.sort(key=position)      # stable: the order within a file is kept
