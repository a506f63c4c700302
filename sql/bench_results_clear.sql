-- bench_results_clear: removes every stored result before a bench run. No parameters.
TRUNCATE tetto.surface, tetto.building
