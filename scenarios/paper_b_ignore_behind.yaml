# Variant of paper_b (not the paper's scenario): the same values, with the reading that
# objects behind a UAV do not act on it (docs/model.md, 'objects_behind'). Under the printed
# reading ("act") every level but the double integrator hits obstacle 1; see reports/.
base: paper_b.yaml
name: paper_b_ignore_behind
description: "paper_b with the objects-behind reading: objects behind a UAV (line of sight more than 90 deg off its velocity) do not act"
readings: {objects_behind: ignore}
