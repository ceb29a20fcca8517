"""Suite-wide test order: the longest files first.

``python -m pytest`` runs one file per xdist worker (``--dist loadfile``) and hands the files
out in collection order. Left in alphabetical order the long study and shear-test files come
last, and one worker ends minutes before the other. Starting with the longest (longest
processing time first) lets both workers end together. Within a file the order is unchanged,
and files not listed keep their order after the listed ones.

Order from a ``--junitxml`` report of ``python -m pytest`` (cold numba cache, 2 workers,
18 Dec 2026), seconds per file: 180, 167, about 115 (the pipeline file on one seed), 103, 82, 79,
76, 67, 58, 54, 39, 36, 27, 25, 25, 19, 19, 19.
"""

LONGEST_FIRST = (
    "micro/scenes/test_shear_tests_physics.py",
    "studies/test_shear_studies.py",
    "studies/test_pipeline.py",
    "micro/dem/test_effects.py",
    "micro/scenes/test_critical_state.py",
    "studies/test_cohesion_vs_adhesion_study.py",
    "studies/test_cross_scale_study.py",
    "micro/scenes/test_jenike.py",
    "studies/test_accuracy_cost.py",
    "studies/test_yield_locus_study.py",
    "studies/test_calibration.py",
    "homogenize/test_yield_locus.py",
    "macro/test_macro_shear_cell.py",
    "micro/scenes/test_replicated_test.py",
    "micro/scenes/test_preparation.py",
    "test_docs_examples.py",
    "macro/test_macro_hard_cases.py",
    "micro/test_afm.py",
)


def pytest_collection_modifyitems(session, config, items):
    rank = {name: k for k, name in enumerate(LONGEST_FIRST)}

    def position(item):
        path = item.nodeid.split("::", 1)[0]
        return rank.get(path.removeprefix("tests/"), len(rank))

    items.sort(key=position)      # stable: the order within a file is kept
