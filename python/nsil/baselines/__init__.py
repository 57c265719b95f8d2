"""The paper's end-to-end neural baselines (issue 20), beside which N-S is measured: IL (one
diffusion policy over whole tasks) and the hierarchical H-IL and H-IL Dense. They learn from
full-task demonstrations (:mod:`nsil.baselines.full_task`); N-S from skill demonstrations."""
