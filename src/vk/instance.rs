//! The loader, the instance, and the validation messenger.

use crate::error::{Error, Result};
use ash::{ext::debug_utils, vk};
use std::ffi::{c_void, CStr};
use std::sync::{Arc, Mutex};

/// The Khronos validation layer's name.
pub const VALIDATION_LAYER: &CStr = c"VK_LAYER_KHRONOS_validation";

/// Every warning or error the validation layer raised, in order. Tests treat any entry as a
/// failure; the CLI prints them and exits 1.
#[derive(Debug, Clone, Default)]
pub struct ValidationLog(Arc<Mutex<Vec<String>>>);

impl ValidationLog {
    /// The messages so far.
    pub fn messages(&self) -> Vec<String> {
        self.0.lock().map(|m| m.clone()).unwrap_or_default()
    }

    fn push(&self, message: String) {
        if let Ok(mut m) = self.0.lock() {
            m.push(message);
        }
    }
}

/// The loaded entry points, the instance, and its messenger when validation is on.
pub(crate) struct Instance {
    // Holds libvulkan loaded for as long as the instance lives.
    #[allow(dead_code)]
    entry: ash::Entry,
    pub instance: ash::Instance,
    pub debug_utils: Option<debug_utils::Instance>,
    messenger: vk::DebugUtilsMessengerEXT,
    // Kept alive for the messenger's user-data pointer; freed after the messenger.
    log: Option<Box<ValidationLog>>,
}

impl Instance {
    /// Loads libvulkan and creates an instance, with the validation layer and a messenger that
    /// records into `log` when `validation` is set.
    pub fn new(validation: bool) -> Result<Self> {
        // SAFETY: loading the system loader runs its initialisers; nothing else is shared.
        let entry = unsafe { ash::Entry::load() }.map_err(|e| Error::NoLoader(e.to_string()))?;

        // SAFETY: plain queries on a valid entry.
        let layers = unsafe { entry.enumerate_instance_layer_properties() }.map_err(super::check("vkEnumerateInstanceLayerProperties"))?;
        // SAFETY: a plain query on a valid entry.
        let extensions = unsafe { entry.enumerate_instance_extension_properties(None) }
            .map_err(super::check("vkEnumerateInstanceExtensionProperties"))?;
        let has_layer = layers.iter().any(|l| l.layer_name_as_c_str() == Ok(VALIDATION_LAYER));
        let has_debug_utils = extensions.iter().any(|e| e.extension_name_as_c_str() == Ok(debug_utils::NAME));
        if validation && !has_layer {
            return Err(Error::NoValidationLayer);
        }

        let app = vk::ApplicationInfo::default()
            .application_name(c"bumpbake")
            .application_version(vk::make_api_version(0, 0, 1, 0))
            .api_version(vk::API_VERSION_1_2);
        let layer_ptrs: Vec<*const i8> = if validation { vec![VALIDATION_LAYER.as_ptr()] } else { Vec::new() };
        // debug_utils gives object names to any tool that looks (RenderDoc, the layer's messages).
        let ext_ptrs: Vec<*const i8> = if has_debug_utils { vec![debug_utils::NAME.as_ptr()] } else { Vec::new() };

        // The layer's own extension turns on synchronization validation and best-practices
        // checks as well as the core ones.
        let layer_extensions = if validation {
            // SAFETY: a plain query on a valid entry; the layer name is a NUL-terminated constant.
            unsafe { entry.enumerate_instance_extension_properties(Some(VALIDATION_LAYER)) }.unwrap_or_default()
        } else {
            Vec::new()
        };
        let has_features = layer_extensions.iter().any(|e| e.extension_name_as_c_str() == Ok(ash::ext::validation_features::NAME));
        let mut ext_ptrs = ext_ptrs;
        if has_features {
            ext_ptrs.push(ash::ext::validation_features::NAME.as_ptr());
        }
        let enables = [vk::ValidationFeatureEnableEXT::SYNCHRONIZATION_VALIDATION, vk::ValidationFeatureEnableEXT::BEST_PRACTICES];
        let mut features = vk::ValidationFeaturesEXT::default().enabled_validation_features(&enables);
        let log = validation.then(|| Box::new(ValidationLog::default()));
        let mut messenger_info = log.as_ref().map(|log| messenger_create_info(log));
        let mut create_info =
            vk::InstanceCreateInfo::default().application_info(&app).enabled_layer_names(&layer_ptrs).enabled_extension_names(&ext_ptrs);
        if let Some(info) = messenger_info.as_mut() {
            // Also catches messages from vkCreateInstance/vkDestroyInstance themselves.
            create_info = create_info.push_next(info);
        }
        if has_features {
            create_info = create_info.push_next(&mut features);
        }
        // SAFETY: every pointer in create_info outlives the call.
        let instance = unsafe { entry.create_instance(&create_info, None) }.map_err(|result| match result {
            // The loader works but found no driver (no ICD installed, or VK_DRIVER_FILES empty).
            vk::Result::ERROR_INCOMPATIBLE_DRIVER => Error::NoDevice("vkCreateInstance: the Vulkan loader found no driver".into()),
            other => super::check("vkCreateInstance")(other),
        })?;

        let debug_utils = has_debug_utils.then(|| debug_utils::Instance::new(&entry, &instance));
        let mut messenger = vk::DebugUtilsMessengerEXT::null();
        if let (Some(du), Some(log)) = (&debug_utils, &log) {
            // SAFETY: the instance is valid and the user data (log) outlives the messenger.
            match unsafe { du.create_debug_utils_messenger(&messenger_create_info(log), None) } {
                Ok(m) => messenger = m,
                Err(e) => {
                    // SAFETY: the instance was just created, owns no child object yet, and is not used again.
                    unsafe { instance.destroy_instance(None) };
                    return Err(super::check("vkCreateDebugUtilsMessengerEXT")(e));
                }
            }
        } else if validation {
            // SAFETY: the instance was just created, owns no child object yet, and is not used again.
            unsafe { instance.destroy_instance(None) };
            return Err(Error::NoDevice("validation needs VK_EXT_debug_utils, which the loader lacks".into()));
        }
        Ok(Self { entry, instance, debug_utils, messenger, log })
    }

    /// The validation log, when validation is on.
    pub fn log(&self) -> Option<&ValidationLog> {
        self.log.as_deref()
    }
}

impl Drop for Instance {
    fn drop(&mut self) {
        // SAFETY: the device and everything created from it are gone (Context drops them first).
        unsafe {
            if let Some(du) = &self.debug_utils {
                if self.messenger != vk::DebugUtilsMessengerEXT::null() {
                    du.destroy_debug_utils_messenger(self.messenger, None);
                }
            }
            self.instance.destroy_instance(None);
        }
    }
}

fn messenger_create_info(log: &ValidationLog) -> vk::DebugUtilsMessengerCreateInfoEXT<'static> {
    vk::DebugUtilsMessengerCreateInfoEXT::default()
        .message_severity(vk::DebugUtilsMessageSeverityFlagsEXT::WARNING | vk::DebugUtilsMessageSeverityFlagsEXT::ERROR)
        .message_type(
            vk::DebugUtilsMessageTypeFlagsEXT::GENERAL
                | vk::DebugUtilsMessageTypeFlagsEXT::VALIDATION
                | vk::DebugUtilsMessageTypeFlagsEXT::PERFORMANCE,
        )
        .pfn_user_callback(Some(on_message))
        .user_data(log as *const ValidationLog as *mut c_void)
}

/// Records a validation message. Never panics: it runs inside the driver's call stack.
unsafe extern "system" fn on_message(
    severity: vk::DebugUtilsMessageSeverityFlagsEXT,
    kind: vk::DebugUtilsMessageTypeFlagsEXT,
    data: *const vk::DebugUtilsMessengerCallbackDataEXT<'_>,
    user: *mut c_void,
) -> vk::Bool32 {
    if data.is_null() || user.is_null() {
        return vk::FALSE;
    }
    // SAFETY: the layer passes valid callback data; user is the ValidationLog we registered.
    let data = unsafe { &*data };
    let text = if data.p_message.is_null() {
        "(no message)".to_string()
    } else {
        // SAFETY: the layer passes a NUL-terminated message that lives for the call (checked non-null above).
        unsafe { CStr::from_ptr(data.p_message) }.to_string_lossy().into_owned()
    };
    // Best practices flags the debugging extensions that validation itself needs enabled; that
    // one message says nothing about bumpbake's use of Vulkan.
    let id = if data.p_message_id_name.is_null() {
        String::new()
    } else {
        // SAFETY: as above, for the message id (checked non-null).
        unsafe { CStr::from_ptr(data.p_message_id_name) }.to_string_lossy().into_owned()
    };
    if id == "UNASSIGNED-BestPractices-vkCreateInstance-specialuse-extension-debugging" {
        return vk::FALSE;
    }
    // SAFETY: user is the ValidationLog registered with the messenger, which outlives it (checked non-null above).
    let log = unsafe { &*(user as *const ValidationLog) };
    log.push(format!("{severity:?} {kind:?}: {text}"));
    vk::FALSE
}
