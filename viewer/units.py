"""The axes and unit an OBJ file is taken in, since OBJ says neither (no imports: the command line
reads these while it builds its help)."""

OBJ_UP_AXIS = "y"

#: the length of an OBJ file's unit in metres: centimetres, USD's own default unit (USD and glTF
#: outputs of an OBJ use it unless --meters-per-unit gives another)
OBJ_METERS_PER_UNIT = 0.01
