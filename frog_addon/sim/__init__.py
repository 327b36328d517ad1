"""The frog in MuJoCo: MJCF export and compilation (`mjcf`), the recurrent
controller, the batched evaluation of episodes, one network's replay (`trajectory`), the
jump metrics and the reader of what earlier versions wrote (`old_folders`). Imports
`model` only."""
