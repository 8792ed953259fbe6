"""Run folders (:mod:`.folder`), the train/evaluate/render/report commands, reports and plots."""
