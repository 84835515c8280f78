//! Map loading against real files: every reference map and every map we ship, facts from SPEC 7,
//! error messages, and a property test that the reader never panics on arbitrary or mutated text.

use std::path::Path;
use std::sync::LazyLock;

use adversar::{Map, MapError, MapErrorKind, Pos};
use adversar_tests::{map_files, maps_dir, read_text, reference_map_text, reference_maps_dir};
use proptest::prelude::*;

/// Parses a file, panicking with the file name and every error when it does not load.
fn load(path: &Path) -> Map {
    Map::parse(&read_text(path)).unwrap_or_else(|errors| panic!("{}: {}", path.display(), joined(&errors)))
}

/// Parses one reference map by file name.
fn reference(name: &str) -> Map {
    load(&reference_maps_dir().join(name))
}

/// Parses one of our maps by file name.
fn ours(name: &str) -> Map {
    load(&maps_dir().join(name))
}

/// The Display output of every error, one per line.
fn joined(errors: &[MapError]) -> String {
    errors.iter().map(ToString::to_string).collect::<Vec<_>>().join("\n")
}

/// Every `.txt` file in `dir` loads and survives read, write, read unchanged; failures are listed together.
fn assert_all_load_and_round_trip(dir: &Path) -> usize {
    let files = map_files(dir);
    assert!(!files.is_empty(), "no map files in {}", dir.display());
    let mut failures = Vec::new();
    for path in &files {
        let name = path.file_name().map_or_else(String::new, |n| n.to_string_lossy().into_owned());
        match Map::parse(&read_text(path)) {
            Err(errors) => failures.push(format!("{name}:\n{}", joined(&errors))),
            Ok(map) => match Map::parse(&map.to_text()) {
                Ok(again) if again == map => {}
                Ok(_) => failures.push(format!("{name}: reading what we wrote gives another map")),
                Err(errors) => failures.push(format!("{name}: reading what we wrote fails:\n{}", joined(&errors))),
            },
        }
    }
    assert!(failures.is_empty(), "{} of {} maps failed:\n{}", failures.len(), files.len(), failures.join("\n"));
    files.len()
}

#[test]
fn every_shipped_map_loads_and_round_trips() {
    assert_all_load_and_round_trip(&maps_dir());
}

#[test]
fn shipped_maps_are_written_as_we_write_them() {
    // Our files use LF and exactly the characters `to_text` produces, so saving one changes nothing.
    for path in map_files(&maps_dir()) {
        let text = read_text(&path);
        assert_eq!(load(&path).to_text(), text, "{}", path.display());
    }
}

#[test]
fn shipped_maps_have_the_documented_sizes() {
    for (name, side, agents, targets) in [
        ("training_room.txt", 20, 3, 2),
        ("map_a.txt", 20, 3, 2),
        ("map_b.txt", 20, 3, 2),
        ("corridor_7x7.txt", 7, 1, 1),
        ("two_rooms_10x10.txt", 10, 2, 2),
        ("maze_12x12.txt", 12, 3, 2),
    ] {
        let map = ours(name);
        assert_eq!((map.rows(), map.cols()), (side, side), "{name}");
        assert_eq!((map.starts().len(), map.targets().len()), (agents, targets), "{name}");
    }
}

#[test]
fn map_a_and_map_b_share_terrain_and_starts_but_not_targets() {
    let (a, b, room) = (ours("map_a.txt"), ours("map_b.txt"), ours("training_room.txt"));
    assert_eq!(a.cells(), b.cells());
    assert_eq!(a.starts(), b.starts());
    assert_eq!(a.starts(), room.starts());
    assert_ne!(a.targets(), b.targets());
    assert_eq!(a.with_targets(b.targets().to_vec()).unwrap(), b);
    // Map A keeps one target where the training room has it and moves the other.
    assert_eq!(a.targets()[0], room.targets()[0]);
    assert_ne!(a.targets()[1], room.targets()[1]);
    // Map B moves both.
    assert!(b.targets().iter().all(|t| !room.targets().contains(t)));
}

#[test]
fn two_rooms_are_joined_by_one_door() {
    let map = ours("two_rooms_10x10.txt");
    let gaps: Vec<usize> = (1..9).filter(|&r| map.is_free(Pos::new(r, 5))).collect();
    assert_eq!(gaps, vec![4]);
}

#[test]
fn several_problems_are_all_reported_with_row_and_column() {
    let text = "######\n#1x1 #\n#  $ ##\n# 3 C#\n## ###\n";
    let errors = Map::parse(text).unwrap_err();
    let shown = joined(&errors);
    for expected in [
        "row 1, column 2: unknown character 'x'",
        "row 1, column 3: agent 1 appears twice",
        "row 2, column 3: unknown character '$'",
        "row 2, column 6: ragged row: 7 cells, the first row has 6",
        "row 3, column 2: agent 2 is missing but a higher digit is present",
        "row 3, column 4: target A is missing but a later letter is present",
        "row 4, column 2: the outer ring must be walls",
    ] {
        assert!(shown.contains(expected), "missing {expected:?} in:\n{shown}");
    }
    assert_eq!(errors.len(), 7, "{shown}");
}

#[test]
fn every_unreachable_target_is_reported() {
    let text = "########\n#1 #A# #\n#  ### #\n#   #B #\n########\n";
    let errors = Map::parse(text).unwrap_err();
    assert_eq!(
        errors,
        vec![MapError::at(1, 4, MapErrorKind::Unreachable), MapError::at(3, 5, MapErrorKind::Unreachable)]
    );
    assert_eq!(errors[0].to_string(), "row 1, column 4: no agent can reach this target");
}

#[test]
fn problems_without_a_place_say_so() {
    let errors = Map::parse("#####\n#   #\n#####\n").unwrap_err();
    assert_eq!(joined(&errors), "the map has no agent start ('1'-'9')");
    let errors = Map::parse(&"#".repeat(65)).unwrap_err();
    assert_eq!(joined(&errors), "the map is 1x65; at most 64x64 is allowed");
}

/// Characters the format gives meaning to, plus a few it rejects, so random text reaches every branch.
const ALPHABET: &[char] = &[
    '#', '#', '#', ' ', ' ', ' ', '!', '0', '1', '2', '3', '9', 'A', 'B', 'C', 'H', 'I', 'Z', '$', 'x', '\t', '\r',
    '\n',
];

/// One random edit of a map text.
#[derive(Debug, Clone)]
enum Edit {
    Replace(prop::sample::Index, char),
    Insert(prop::sample::Index, char),
    Delete(prop::sample::Index),
    DropLine(prop::sample::Index),
}

fn any_char() -> impl Strategy<Value = char> {
    prop_oneof![4 => prop::sample::select(ALPHABET), 1 => any::<char>()]
}

fn edit() -> impl Strategy<Value = Edit> {
    prop_oneof![
        (any::<prop::sample::Index>(), any_char()).prop_map(|(i, c)| Edit::Replace(i, c)),
        (any::<prop::sample::Index>(), any_char()).prop_map(|(i, c)| Edit::Insert(i, c)),
        any::<prop::sample::Index>().prop_map(Edit::Delete),
        any::<prop::sample::Index>().prop_map(Edit::DropLine),
    ]
}

/// Applies the edits in order to `text`.
fn mutate(text: &str, edits: &[Edit]) -> String {
    let mut chars: Vec<char> = text.chars().collect();
    for edit in edits {
        match edit {
            Edit::Replace(i, c) if !chars.is_empty() => {
                let at = i.index(chars.len());
                chars[at] = *c;
            }
            Edit::Insert(i, c) => chars.insert(i.index(chars.len() + 1), *c),
            Edit::Delete(i) if !chars.is_empty() => {
                chars.remove(i.index(chars.len()));
            }
            Edit::DropLine(i) => {
                let joined: String = chars.iter().collect();
                let mut lines: Vec<&str> = joined.split_inclusive('\n').collect();
                if !lines.is_empty() {
                    lines.remove(i.index(lines.len()));
                }
                chars = lines.concat().chars().collect();
            }
            Edit::Replace(..) | Edit::Delete(_) => {}
        }
    }
    chars.into_iter().collect()
}

/// What must hold for any input: errors are placed inside the text, and a parsed map round-trips.
fn check(text: &str) -> Result<(), TestCaseError> {
    match Map::parse(text) {
        Err(errors) => {
            prop_assert!(!errors.is_empty(), "a failed parse must say why");
            let lines: Vec<&str> = text.lines().collect();
            for error in &errors {
                // Display must not panic either.
                let _ = error.to_string();
                if let Some(row) = error.row {
                    prop_assert!(row < lines.len(), "{error} but the text has {} lines", lines.len());
                    if let Some(col) = error.col {
                        let len = lines[row].chars().count();
                        prop_assert!(col <= len, "{error} but row {row} has {len} characters");
                    }
                }
            }
        }
        Ok(map) => {
            let written = map.to_text();
            prop_assert_eq!(Map::parse(&written), Ok(map.clone()));
            prop_assert_eq!(Map::parse(&written).map(|m| m.to_text()), Ok(written));
        }
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]

    #[test]
    fn parse_never_panics_on_arbitrary_bytes(bytes in prop::collection::vec(any::<u8>(), 0..1024)) {
        check(&String::from_utf8_lossy(&bytes))?;
    }

    #[test]
    fn parse_never_panics_on_format_like_text(chars in prop::collection::vec(any_char(), 0..600)) {
        check(&chars.into_iter().collect::<String>())?;
    }
}

/// The tests that read the authors' reference maps (`test.sh` skips this module, with a line
/// saying so, when they are absent).
mod reference_maps {
    use super::*;

    #[test]
    fn every_reference_map_loads_and_round_trips() {
        let count = assert_all_load_and_round_trip(&reference_maps_dir());
        // SPEC 7 lists 33 files; fewer means the shared directory is incomplete.
        assert_eq!(count, 33);
    }

    #[test]
    fn reference_training_room_matches_spec() {
        let map = reference("map350_2_multi.txt");
        assert_eq!((map.rows(), map.cols()), (20, 20));
        assert_eq!(map.starts(), &[Pos::new(18, 8), Pos::new(18, 9), Pos::new(18, 10)]);
        assert_eq!(map.targets(), &[Pos::new(1, 3), Pos::new(3, 18)]);
        // SPEC 7 counts free cells with the starts and targets included.
        assert_eq!(map.free_cells().count(), 314);

        // map352_0 is map350_2 without its two letters; map340_2 is its 2-agent twin.
        let empty = reference("map352_0_multi.txt");
        assert!(empty.targets().is_empty());
        assert_eq!(map.with_targets(Vec::new()).unwrap(), empty);
        let two = reference("map340_2_multi.txt");
        assert_eq!(two.starts(), &[Pos::new(18, 8), Pos::new(18, 9)]);
        assert_eq!(two.cells(), map.cells());
    }

    #[test]
    fn reference_obstacle_maps_match_spec() {
        let a = reference("map354_2_multi.txt");
        assert_eq!(a.targets(), &[Pos::new(1, 3), Pos::new(3, 11)]);
        assert_eq!(a.free_cells().count(), 298);
        // 344 and 354 differ only in the agent count.
        let twin = reference("map344_2_multi.txt");
        assert_eq!((twin.cells(), twin.targets(), twin.starts().len()), (a.cells(), a.targets(), 2));
        assert_eq!(reference("map356_2_multi.txt").targets(), &[Pos::new(2, 18), Pos::new(9, 17)]);
        assert_eq!(reference("map358_2_multi.txt").targets(), &[Pos::new(8, 10), Pos::new(5, 1)]);
        assert_eq!(reference("map35_2_multi.txt"), reference("map36_3_multi.txt"));
    }

    #[test]
    fn reference_crlf_maps_have_ten_columns() {
        for name in ["map8_2_multi.txt", "map9_2_multi.txt", "map11_2_multi.txt", "map21_2_multi.txt", "test_map.txt"] {
            let text = reference_map_text(name);
            assert!(text.contains("\r\n"), "{name} should use CRLF line endings");
            let map = reference(name);
            assert_eq!((map.rows(), map.cols()), (10, 10), "{name}");
        }
        assert_eq!(reference("map8_2_multi.txt").starts(), &[Pos::new(7, 4), Pos::new(8, 8)]);
        assert!(reference("test_map.txt").targets().is_empty());
    }

    #[test]
    fn reference_pits_read_as_floor() {
        let text = reference_map_text("map1_2_multi.txt");
        let pits = text.chars().filter(|&c| c == '!').count();
        assert_eq!(pits, 26);
        let map = reference("map1_2_multi.txt");
        // SPEC 7 counts 172 free cells without the pits; we read them as floor.
        assert_eq!(map.free_cells().count(), 172 + pits);
        assert_eq!(map.targets(), &[Pos::new(2, 18), Pos::new(13, 5)]);
        assert!(!map.to_text().contains('!'));
    }

    #[test]
    fn our_maps_are_not_copies_of_the_reference_ones() {
        let (room, a) = (ours("training_room.txt"), ours("map_a.txt"));
        assert_ne!(room.cells(), reference("map350_2_multi.txt").cells());
        assert_ne!(a.cells(), reference("map354_2_multi.txt").cells());
    }

    /// The reference map texts, read once for the property tests.
    static REFERENCE_TEXTS: LazyLock<Vec<String>> =
        LazyLock::new(|| map_files(&reference_maps_dir()).iter().map(|p| read_text(p)).collect());

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(512))]

        #[test]
        fn parse_never_panics_on_mutated_reference_maps(
            which in any::<prop::sample::Index>(),
            edits in prop::collection::vec(edit(), 0..8),
        ) {
            let text = &REFERENCE_TEXTS[which.index(REFERENCE_TEXTS.len())];
            check(&mutate(text, &edits))?;
        }
    }
}
