"""The symbolic core: cells and the knowledge map (``grid``), worlds and belief sets (``belief``),
shortest paths (``search``). Of the rest of InK it uses only the layout parser
(``ink.envs.layouts``), to read prior files and the paper's W_3 mazes."""
