//! The controllers' `modelDescription.xml` files are a published interface: importers cache
//! them, and their GUIDs are how a binary recognizes its description. This pins every byte (as a
//! SHA-256) and every GUID: the papers' seven controllers to the values before the export layer
//! moved into `fmi2-export`, the signal sources (`waveform`, `sum`) to the values they were added
//! with, so a refactoring of the shared layer cannot change a controller FMU unnoticed. A
//! deliberate interface change updates the table below, in the same commit as the change; a new
//! controller adds its row.

use std::collections::BTreeSet;

use controller_fmu::{description, registry};
use sha2::{Digest, Sha256};

/// (modelIdentifier, SHA-256 of modelDescription.xml, GUID) with the declared start values.
const PINNED: [(&str, &str, &str); 9] = [
    (
        "computed_torque",
        "3fe7f9ec080e7b006e220ecd2a2e568d9628c1914d1b90b4f839475065e537d6",
        "{d2139a55-ba1d-a064-4e96-2d7029049005}",
    ),
    (
        "fo_lag",
        "888f69b486e385dd14f59e8f5b76baa34bff683b4f3bdb13dc1882b8b4d5e532",
        "{370699bb-e13f-ff98-8316-4ff1835c7d75}",
    ),
    (
        "fopd",
        "bd77f21334b0e4118991911d3caab61bc19741abcec8db98854263ca71eaf808",
        "{66bc065b-419d-2336-c44a-64a340b34cd4}",
    ),
    (
        "fopi",
        "77e6b274b824b775a3de83bac1050b352c6d6f668e3e4b5ba35dac5ebe0617be",
        "{bd2b9827-b991-635f-08de-df94c212c183}",
    ),
    (
        "pd",
        "8b9a24adbc528efe403ce9b1f32d48ea4c7d66086085498071f0f9e870573d85",
        "{8b036145-99c6-d9fa-ee45-607ae8850400}",
    ),
    (
        "pi",
        "0316691dab8eee420c56791cf4c6fa10d41b3414922863298eeb4ff80d95d2a3",
        "{47d97d24-e299-ab97-f078-f3b88904d31e}",
    ),
    (
        "pid",
        "b25ae8757462aef4a7ac84925d71b7b6e8102dfda196d3d8abb76b2b4bd17a70",
        "{8b852d5e-7cf8-0b1d-283c-43e3137ecc89}",
    ),
    (
        "waveform",
        "fdad3bcda8baa84e99e4cec66ec1d5faaf904de5dab646d47f251601e9035235",
        "{90578468-7319-2c4e-f95d-74a11f8033bd}",
    ),
    (
        "sum",
        "416522860e1f09386e8958a090b26e409e80b2a5ce729944fcb5ecbb7c283417",
        "{0d37d81c-c603-3cd9-2acd-70f24c6e256f}",
    ),
];

#[test]
fn descriptions_and_guids_are_byte_identical_to_the_pinned_ones() {
    for (id, sha, guid) in PINNED {
        let info = registry::find(id).unwrap_or_else(|| panic!("no controller {id}"));
        let xml = description::model_description(info, &info.start_values());
        let digest: String = Sha256::digest(xml.as_bytes())
            .iter()
            .map(|b| format!("{b:02x}"))
            .collect();
        assert_eq!(digest, sha, "{id}: modelDescription.xml changed");
        assert_eq!(description::default_guid(info), guid, "{id}: GUID changed");
    }
}

#[test]
fn every_registered_controller_is_pinned_once() {
    let pinned: BTreeSet<&str> = PINNED.iter().map(|(id, ..)| *id).collect();
    assert_eq!(pinned.len(), PINNED.len(), "a controller is pinned twice");
    let registered: BTreeSet<&str> = registry::CONTROLLERS
        .iter()
        .map(|c| c.model_identifier.as_ref())
        .collect();
    assert_eq!(
        registered, pinned,
        "pin a new controller's description here when it is added"
    );
}
